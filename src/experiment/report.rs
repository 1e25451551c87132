//! What `implicit-goals bench` reports: one row per domain, size and
//! number of human models, as JSON or as a table for a terminal.

use serde::Serialize;

/// Mean time per phase, in milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PhaseMs {
    /// Bottlenecks.
    pub bottlenecks: f64,
    /// Achievability and maximal sets.
    pub achievability: f64,
    /// Expected costs of the strategies.
    pub strategy: f64,
    /// All of it.
    pub total: f64,
}

/// One row of the report (`bench --json`, docs/method.md, The paper's experiment).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Domain name.
    pub domain: &'static str,
    /// Grid size n (n x n).
    pub size: usize,
    /// Human models per instance.
    pub humans: usize,
    /// Instances that completed.
    pub trials: usize,
    /// Instances whose analysis failed (each is reported on stderr).
    pub failed: usize,
    /// Mean |H|.
    pub candidates_mean: f64,
    /// Mean |B0|.
    pub unachievable_mean: f64,
    /// Mean number of maximal achievable sets.
    pub maximal_sets_mean: f64,
    /// Questions asked by `optimal`.
    pub queries_optimal_mean: f64,
    /// Their standard deviation.
    pub queries_optimal_sd: f64,
    /// Questions asked by `query_all`.
    pub queries_query_all_mean: f64,
    /// Their standard deviation.
    pub queries_query_all_sd: f64,
    /// `100 (1 - optimal / query_all)` of the means.
    pub reduction_pct: f64,
    /// Mean time per phase.
    pub ms: PhaseMs,
    /// Worst time per phase.
    pub ms_max: PhaseMs,
    /// Share of maximal sets whose value is exact (the others are ordered
    /// policies' values), in percent.
    pub values_exact_pct: f64,
    /// With `--baseline`: the paper's method's mean time per phase on the
    /// instances it could take (`null` if none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline_ms: Option<Option<PhaseMs>>,
    /// With `--baseline`: its mean total time over ours on those instances.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speedup: Option<Option<f64>>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// One row per domain, size and number of human models.
    pub rows: Vec<Row>,
}

/// The report as a table for a terminal.
pub fn table(report: &Report) -> String {
    let mut out = String::from(
        "domain      size humans trials fail  |H|   |B0|  max  queries optimal  queries query_all  reduction  ms bottl.  ms achiev.  ms strat.  ms total  ms worst  exact%  speedup\n",
    );
    for r in &report.rows {
        out.push_str(&format!(
            "{:<11} {:>4} {:>6} {:>6} {:>4} {:>5.1} {:>5.1} {:>4.1}  {:>6.2} ± {:<6.2}   {:>6.2} ± {:<6.2}   {:>8.1}%  {:>9.2}  {:>10.2}  {:>9.2}  {:>8.2}  {:>8.2}  {:>6.1}\n",
            r.domain, r.size, r.humans, r.trials, r.failed, r.candidates_mean, r.unachievable_mean, r.maximal_sets_mean,
            r.queries_optimal_mean, r.queries_optimal_sd, r.queries_query_all_mean, r.queries_query_all_sd,
            r.reduction_pct, r.ms.bottlenecks, r.ms.achievability, r.ms.strategy, r.ms.total, r.ms_max.total, r.values_exact_pct
        ));
        out.pop();
        match r.speedup {
            Some(Some(x)) => out.push_str(&format!("  {x:>7.1}x\n")),
            Some(None) => out.push_str("        -\n"),
            None => out.push('\n'),
        }
    }
    out
}
