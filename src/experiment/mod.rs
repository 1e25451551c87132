//! `implicit-goals bench`: the paper's experiment (docs/method.md). For each
//! domain, size and number of human models, draw instances, time each
//! phase of the analysis, and count the questions `optimal` and
//! `query_all` ask users with random true subgoal sets.

pub mod baseline;
pub mod domains;
pub mod report;

use std::io::{IsTerminal, Write};
use std::time::Instant;

use domains::{instance, Domain};
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::{Budget, Phase, Planner, SessionRequest, StrategyKind, Task};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use report::{PhaseMs, Report, Row};

/// What to run (the options of `implicit-goals bench`).
#[derive(Debug, Clone, clap::Args)]
pub struct BenchConfig {
    /// Domains to run, in order.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "maze,four_rooms,puddle,rocks"
    )]
    pub domains: Vec<Domain>,
    /// Grid sizes n (n x n).
    #[arg(long, value_delimiter = ',', default_value = "4,6,8")]
    pub sizes: Vec<usize>,
    /// Numbers of human models.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20")]
    pub humans: Vec<usize>,
    /// Obstacle density.
    #[arg(long, default_value_t = 0.1)]
    pub density: f64,
    /// Instances (each with a random true subgoal set) per row.
    #[arg(long, default_value_t = 10)]
    pub trials: usize,
    /// Base seed; the same seed gives the same instances.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Product states per exact value (past them, ordered policies).
    #[arg(long, default_value_t = implicit_goals_core::budget::DEFAULT_PRODUCT_STATES)]
    pub max_product_states: usize,
    /// Also run the paper's method on every instance it can take (at most
    /// 12 candidates, fixed priors), fail if it disagrees on the candidates
    /// or the expected number of questions, and report the speed ratio.
    #[arg(long)]
    pub baseline: bool,
}

fn mean_sd(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// One analysed instance.
struct Trial {
    candidates: usize,
    unachievable: usize,
    maximal_sets: usize,
    exact_values: usize,
    optimal: usize,
    query_all: usize,
    ms: PhaseMs,
    baseline_ms: Option<PhaseMs>,
}

/// Why a trial produced no row entry.
enum TrialError {
    /// The instance could not be analysed (reported, skipped).
    Skipped(String),
    /// The baseline disagrees with the fast path: the bench fails.
    Disagreement(String),
}

fn run_trial(
    domain: Domain,
    size: usize,
    humans: usize,
    density: f64,
    seed: u64,
    with_baseline: bool,
    budget: Budget,
) -> Result<Trial, TrialError> {
    use TrialError::{Disagreement, Skipped};
    let drawn = instance(domain, size, humans, density, seed);
    let request = SessionRequest {
        robot: drawn.robot,
        humans: drawn.humans,
        options: None,
    };
    let started = Instant::now();
    let task = Task::from_request(&request, &implicit_goals_core::SizeLimits::default())
        .map_err(|e| Skipped(format!("{e:?}")))?;
    let baseline_task = with_baseline.then(|| task.clone());
    let mut phase_started: [Option<Instant>; 3] = [None; 3];
    let mut monitor = |phase: Phase, _: usize, _: usize| {
        let slot = &mut phase_started[phase as usize];
        slot.get_or_insert_with(Instant::now);
        Ok(())
    };
    let mut planner =
        Planner::analyze(task, budget, &mut monitor).map_err(|e| Skipped(e.to_string()))?;
    let finished = Instant::now();
    let at = |i: usize| phase_started[i].unwrap_or(finished);
    let ms = |from: Instant, to: Instant| to.saturating_duration_since(from).as_secs_f64() * 1e3;
    let times = PhaseMs {
        bottlenecks: ms(started, at(1)),
        achievability: ms(at(1), at(2)),
        strategy: ms(at(2), finished),
        total: ms(started, finished),
    };
    let analysis = planner.analysis();
    let n = analysis.candidates.len();
    let (unachievable, maximal_sets) = (analysis.unachievable.len(), analysis.maximal_sets.len());
    let exact_values = analysis
        .maximal_sets
        .iter()
        .filter(|m| m.value_exact)
        .count();
    // A random true subgoal set: each candidate with probability 1/2.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7a7a);
    let truth: CandidateSet = (0..n).filter(|_| rng.gen_bool(0.5)).collect();
    let optimal = planner
        .count_queries(StrategyKind::Optimal, truth)
        .map_err(|e| Skipped(e.to_string()))?;
    let query_all = planner
        .count_queries(StrategyKind::QueryAll, truth)
        .map_err(|e| Skipped(e.to_string()))?;
    let baseline_ms = match baseline_task.map(|p| baseline::run(&p)) {
        None | Some(Err(_)) => None,
        Some(Ok(result)) => {
            let analysis = planner.analysis();
            if result.candidates != analysis.candidates {
                return Err(Disagreement(format!(
                    "candidates: baseline {:?}, ours {:?}",
                    result.candidates, analysis.candidates
                )));
            }
            if (result.expected_cost - analysis.expected_cost_strategy).abs() > 1e-6 {
                return Err(Disagreement(format!(
                    "expected questions: baseline {}, ours {}",
                    result.expected_cost, analysis.expected_cost_strategy
                )));
            }
            Some(result.ms)
        }
    };
    Ok(Trial {
        candidates: n,
        unachievable,
        maximal_sets,
        exact_values,
        optimal,
        query_all,
        ms: times,
        baseline_ms,
    })
}

/// Runs the benchmark; `progress(done, total)` after each instance. Fails
/// when the baseline disagrees with the fast path on any instance.
pub fn run(config: &BenchConfig, progress: &mut dyn FnMut(usize, usize)) -> Result<Report, String> {
    let total = config.domains.len() * config.sizes.len() * config.humans.len() * config.trials;
    let mut done = 0;
    let mut rows = Vec::new();
    for &domain in &config.domains {
        for &size in &config.sizes {
            for &humans in &config.humans {
                let (mut trials, mut failed) = (Vec::new(), 0);
                for t in 0..config.trials {
                    let seed = config.seed.wrapping_add(1_000_003 * t as u64);
                    let at = format!(
                        "{} {size}x{size}, {humans} humans, seed {seed}",
                        domain.name()
                    );
                    let budget = Budget {
                        product_states: config.max_product_states,
                        ..Budget::default()
                    };
                    let trial = run_trial(
                        domain,
                        size,
                        humans,
                        config.density,
                        seed,
                        config.baseline,
                        budget,
                    );
                    match trial {
                        Ok(trial) => trials.push(trial),
                        Err(TrialError::Skipped(e)) => {
                            failed += 1;
                            eprintln!("{at}: {e}")
                        }
                        Err(TrialError::Disagreement(e)) => {
                            return Err(format!("{at}: the baseline disagrees: {e}"))
                        }
                    }
                    done += 1;
                    progress(done, total);
                }
                let mut row = row(domain, size, humans, &trials, config.baseline);
                row.failed = failed;
                rows.push(row);
            }
        }
    }
    Ok(Report { rows })
}

fn row(domain: Domain, size: usize, humans: usize, trials: &[Trial], with_baseline: bool) -> Row {
    let of = |f: &dyn Fn(&Trial) -> f64| mean_sd(&trials.iter().map(f).collect::<Vec<_>>());
    let (optimal, optimal_sd) = of(&|t| t.optimal as f64);
    let (query_all, query_all_sd) = of(&|t| t.query_all as f64);
    let worst = |f: &dyn Fn(&Trial) -> f64| trials.iter().map(f).fold(0.0, f64::max);
    let sets: usize = trials.iter().map(|t| t.maximal_sets).sum();
    let exact: usize = trials.iter().map(|t| t.exact_values).sum();
    Row {
        domain: domain.name(),
        size,
        humans,
        trials: trials.len(),
        failed: 0,
        candidates_mean: of(&|t| t.candidates as f64).0,
        unachievable_mean: of(&|t| t.unachievable as f64).0,
        maximal_sets_mean: of(&|t| t.maximal_sets as f64).0,
        queries_optimal_mean: optimal,
        queries_optimal_sd: optimal_sd,
        queries_query_all_mean: query_all,
        queries_query_all_sd: query_all_sd,
        reduction_pct: if query_all > 0.0 {
            100.0 * (1.0 - optimal / query_all)
        } else {
            0.0
        },
        ms: PhaseMs {
            bottlenecks: of(&|t| t.ms.bottlenecks).0,
            achievability: of(&|t| t.ms.achievability).0,
            strategy: of(&|t| t.ms.strategy).0,
            total: of(&|t| t.ms.total).0,
        },
        ms_max: PhaseMs {
            bottlenecks: worst(&|t| t.ms.bottlenecks),
            achievability: worst(&|t| t.ms.achievability),
            strategy: worst(&|t| t.ms.strategy),
            total: worst(&|t| t.ms.total),
        },
        values_exact_pct: if sets > 0 {
            100.0 * exact as f64 / sets as f64
        } else {
            100.0
        },
        baseline_ms: with_baseline.then(|| baseline_means(trials).map(|(ms, _)| ms)),
        speedup: with_baseline
            .then(|| baseline_means(trials).map(|(ms, ours)| ms.total / ours.max(1e-9))),
    }
}

/// Mean baseline phases and our mean total over the trials the baseline ran.
fn baseline_means(trials: &[Trial]) -> Option<(PhaseMs, f64)> {
    let paired: Vec<(&PhaseMs, f64)> = trials
        .iter()
        .filter_map(|t| t.baseline_ms.as_ref().map(|b| (b, t.ms.total)))
        .collect();
    if paired.is_empty() {
        return None;
    }
    let n = paired.len() as f64;
    let sum = |f: &dyn Fn(&PhaseMs) -> f64| paired.iter().map(|(b, _)| f(b)).sum::<f64>() / n;
    Some((
        PhaseMs {
            bottlenecks: sum(&|b| b.bottlenecks),
            achievability: sum(&|b| b.achievability),
            strategy: sum(&|b| b.strategy),
            total: sum(&|b| b.total),
        },
        paired.iter().map(|(_, ours)| ours).sum::<f64>() / n,
    ))
}

/// A progress bar on stderr when it is a terminal.
pub fn progress_bar() -> impl FnMut(usize, usize) {
    let terminal = std::io::stderr().is_terminal();
    move |done, total| {
        if terminal {
            let width = 40;
            let filled = width * done / total.max(1);
            eprint!(
                "\r[{}{}] {done}/{total}",
                "#".repeat(filled),
                " ".repeat(width - filled)
            );
            if done == total {
                eprintln!();
            }
            let _ = std::io::stderr().flush();
        }
    }
}
