//! The stored form of a planner's analysis: what the `analysis` column
//! holds, so that a session continues after a restart without
//! recomputation, and the planner restored from it. Rows written before a
//! field existed still load; the form is kept apart from the core's types
//! so that the core knows nothing of storage.

use serde::{Deserialize, Serialize};

use super::records::SessionRow;
use crate::request::parse_stored_request;

use implicit_goals_core::analysis::record::MaximalSet;
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::Tier;
use implicit_goals_core::{Analysis, Budget, Planner};

#[derive(Serialize, Deserialize)]
struct StoredAnalysis {
    candidates: Vec<u32>,
    bottleneck_in: Vec<Vec<usize>>,
    frequency: Vec<f64>,
    /// Absent in rows written before it existed; recomputed on restore.
    #[serde(default)]
    human_groups: Vec<usize>,
    unachievable: u64,
    maximal_sets: Vec<StoredMaximalSet>,
    expected_cost_strategy: f64,
    expected_cost_query_all: f64,
    /// Absent in rows written before it existed (then unknown).
    #[serde(default)]
    expected_value: Option<f64>,
    #[serde(default)]
    reduced_strategy: bool,
    #[serde(default)]
    approximate_strategy: bool,
}

#[derive(Serialize, Deserialize)]
struct StoredMaximalSet {
    mask: u64,
    value: f64,
    /// Rows written before ordered policies existed hold exact values.
    #[serde(default = "exact")]
    value_exact: bool,
}

fn exact() -> bool {
    true
}

/// The analysis as stored (JSON).
pub fn analysis_to_json(analysis: &Analysis) -> String {
    let stored = StoredAnalysis {
        candidates: analysis.candidates.clone(),
        bottleneck_in: analysis.bottleneck_in.clone(),
        frequency: analysis.frequency.clone(),
        human_groups: analysis.human_groups.clone(),
        unachievable: analysis.unachievable.bits(),
        maximal_sets: analysis
            .maximal_sets
            .iter()
            .map(|m| StoredMaximalSet {
                mask: m.members.bits(),
                value: m.value,
                value_exact: m.value_exact,
            })
            .collect(),
        expected_cost_strategy: analysis.expected_cost_strategy,
        expected_cost_query_all: analysis.expected_cost_query_all,
        expected_value: analysis.expected_value,
        reduced_strategy: analysis.tier == Tier::Reduced,
        approximate_strategy: analysis.tier == Tier::Lookahead,
    };
    serde_json::to_string(&stored).expect("an analysis serializes")
}

/// A stored analysis read back. Its warnings are not stored here (the
/// session's `warnings` column holds their words), so it starts with none.
pub fn analysis_from_json(json: &str) -> Result<Analysis, serde_json::Error> {
    let stored: StoredAnalysis = serde_json::from_str(json)?;
    let tier = if stored.approximate_strategy {
        Tier::Lookahead
    } else if stored.reduced_strategy {
        Tier::Reduced
    } else {
        Tier::Exact
    };
    Ok(Analysis {
        candidates: stored.candidates,
        bottleneck_in: stored.bottleneck_in,
        frequency: stored.frequency,
        human_groups: stored.human_groups,
        unachievable: CandidateSet::from_bits(stored.unachievable),
        maximal_sets: stored
            .maximal_sets
            .into_iter()
            .map(|m| MaximalSet {
                members: CandidateSet::from_bits(m.mask),
                value: m.value,
                value_exact: m.value_exact,
            })
            .collect(),
        expected_cost_strategy: stored.expected_cost_strategy,
        expected_cost_query_all: stored.expected_cost_query_all,
        expected_value: stored.expected_value,
        warnings: Vec::new(),
        tier,
    })
}

/// Why a stored session cannot be brought back into memory.
#[derive(Debug, thiserror::Error)]
#[error("stored session {id} cannot be restored: {reason}")]
pub struct RestoreError {
    /// The session.
    pub id: String,
    /// Why.
    pub reason: String,
}

/// Rebuilds a planner from a stored, computed session: the request is
/// validated again, the analysis is read back, nothing is recomputed.
pub fn restore_planner(row: &SessionRow, budget: Budget) -> Result<Planner, RestoreError> {
    let fail = |reason: String| RestoreError {
        id: row.id.clone(),
        reason,
    };
    let (_, task) = parse_stored_request(&row.request, row.is_scenario())
        .map_err(|e| fail(format!("the stored request no longer validates: {e:?}")))?;
    restore_with_task(row, task, budget)
}

/// Rebuilds a planner for `task` from a stored, computed session's
/// analysis: a scenario's condition is its models under other options,
/// which the analysis does not depend on.
pub fn restore_with_task(
    row: &SessionRow,
    task: implicit_goals_core::Task,
    budget: Budget,
) -> Result<Planner, RestoreError> {
    let fail = |reason: String| RestoreError {
        id: row.id.clone(),
        reason,
    };
    let analysis = row
        .analysis
        .as_deref()
        .ok_or_else(|| fail("no analysis stored".into()))?;
    let analysis = analysis_from_json(analysis).map_err(|e| fail(e.to_string()))?;
    Ok(Planner::restore(task, analysis, budget))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row written before `human_groups`, `value_exact` and the tier
    /// flags existed still loads, with their defaults.
    #[test]
    fn rows_from_earlier_versions_load() {
        let old = r#"{"candidates":[1,2],"bottleneck_in":[[0],[0]],"frequency":[1.0,1.0],
            "unachievable":2,"maximal_sets":[{"mask":1,"value":0.5}],
            "expected_cost_strategy":1.0,"expected_cost_query_all":1.5,
            "warnings":["an old warning"]}"#;
        let analysis = analysis_from_json(old).unwrap();
        assert_eq!(analysis.tier, Tier::Exact);
        assert_eq!(analysis.unachievable, CandidateSet::single(1));
        assert!(analysis.maximal_sets[0].value_exact);
        let again = analysis_from_json(&analysis_to_json(&analysis)).unwrap();
        assert_eq!(again, analysis);
    }

    #[test]
    fn the_tier_round_trips() {
        for tier in [Tier::Exact, Tier::Reduced, Tier::Lookahead] {
            let analysis = Analysis {
                candidates: vec![],
                bottleneck_in: vec![],
                frequency: vec![],
                human_groups: vec![],
                unachievable: CandidateSet::EMPTY,
                maximal_sets: vec![],
                expected_cost_strategy: 0.0,
                expected_cost_query_all: 0.0,
                expected_value: Some(0.5),
                warnings: vec![],
                tier,
            };
            assert_eq!(
                analysis_from_json(&analysis_to_json(&analysis))
                    .unwrap()
                    .tier,
                tier
            );
        }
    }
}
