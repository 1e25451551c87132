//! A session's next step: the open question, or the outcome once finished.

use serde::{Deserialize, Serialize};

use implicit_goals_core::{Planner, Step};

use super::policy::{outcome_view, OutcomeView};
use super::question::candidate_question;

/// `next_query`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NextQuery {
    /// Candidate id.
    pub state: String,
    /// What to show a person.
    pub label: String,
    /// Human models in which it is a bottleneck.
    pub bottleneck_in: Vec<usize>,
    /// `Q(K, N)` under the session's strategy.
    pub expected_remaining_cost: f64,
    /// Answers so far.
    pub asked_so_far: usize,
    /// The question to put to a person (docs/api.md, Questions).
    #[serde(default)]
    pub question: String,
    /// Why it is asked (docs/api.md, Questions).
    #[serde(default)]
    pub explanation: String,
}

/// The session's next query or outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepView {
    /// Set while a question is open.
    pub next_query: Option<NextQuery>,
    /// Set once finished.
    pub outcome: Option<OutcomeView>,
}

/// Renders a step after `asked_so_far` answers.
pub fn step_view(planner: &Planner, step: &Step, asked_so_far: usize) -> StepView {
    match step {
        Step::Ask {
            candidate,
            expected_remaining_cost,
        } => {
            let words = candidate_question(planner, *candidate);
            StepView {
                next_query: Some(NextQuery {
                    state: words.state,
                    label: words.label,
                    bottleneck_in: planner.analysis().bottleneck_in[*candidate].clone(),
                    expected_remaining_cost: *expected_remaining_cost,
                    asked_so_far,
                    question: words.question,
                    explanation: words.explanation,
                }),
                outcome: None,
            }
        }
        Step::Finished(outcome) => StepView {
            next_query: None,
            outcome: Some(outcome_view(planner, outcome)),
        },
    }
}
