//! What a session shows once computed, before any answer: its candidates,
//! the unachievable ones, the maximal achievable sets and the expected
//! costs (docs/api.md, The session body).

use serde::{Deserialize, Serialize};

use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::{Analysis, Task};

/// One entry of `candidates`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateView {
    /// State id.
    pub state: String,
    /// What to show a person.
    pub label: String,
    /// Human models in which it is a bottleneck.
    pub bottleneck_in: Vec<usize>,
}

/// One entry of `maximal_sets`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaximalSetView {
    /// Member ids in state order.
    pub states: Vec<String>,
    /// Its value.
    pub value: f64,
    /// Whether `value` is the optimal value (`false`: an ordered policy's).
    #[serde(default = "exact")]
    pub value_exact: bool,
}

/// The `value_exact` of rows stored before ordered policies existed: their
/// values are exact.
pub fn exact() -> bool {
    true
}

/// `expected_cost`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExpectedCost {
    /// `Q({}, {})` of the session's strategy.
    pub strategy: f64,
    /// `Q({}, {})` of `query_all`.
    pub query_all: f64,
    /// The expected final value under the session's strategy; `null` where
    /// unknown (its tree too large to walk, or a row stored before it).
    #[serde(default)]
    pub value: Option<f64>,
}

/// What is known once the computation is done, before any answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsView {
    /// `candidates`.
    pub candidates: Vec<CandidateView>,
    /// `unachievable` (B0) ids.
    pub unachievable: Vec<String>,
    /// `maximal_sets`.
    pub maximal_sets: Vec<MaximalSetView>,
    /// `expected_cost`.
    pub expected_cost: ExpectedCost,
}

/// Renders the analysis part of the body (once per planner: see
/// [`super::lexicon::Lexicon::results`]).
pub(super) fn results_view(task: &Task, analysis: &Analysis) -> ResultsView {
    let candidates = analysis
        .candidates
        .iter()
        .zip(&analysis.bottleneck_in)
        .map(|(&s, models)| CandidateView {
            state: task.states[s as usize].id.clone(),
            label: task.states[s as usize].display_label().to_owned(),
            bottleneck_in: models.clone(),
        })
        .collect();
    let ids_of = |set: CandidateSet| -> Vec<String> {
        set.iter()
            .map(|i| task.states[analysis.candidates[i] as usize].id.clone())
            .collect()
    };
    ResultsView {
        candidates,
        unachievable: ids_of(analysis.unachievable),
        maximal_sets: analysis
            .maximal_sets
            .iter()
            .map(|m| MaximalSetView {
                states: ids_of(m.members),
                value: m.value,
                value_exact: m.value_exact,
            })
            .collect(),
        expected_cost: ExpectedCost {
            strategy: analysis.expected_cost_strategy,
            query_all: analysis.expected_cost_query_all,
            value: analysis.expected_value,
        },
    }
}
