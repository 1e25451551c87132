//! A session's next step: the open question, or the outcome once finished.

use serde::{Deserialize, Serialize};

use implicit_goals_core::Step;

use super::lexicon::Lexicon;

use super::policy::{outcome_view, OutcomeView};
use super::question::{candidate_question, with_priced_reason};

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

/// `step` after `asked_so_far` answers in words; `None` when it names a
/// candidate, state or action the session does not have (a stored step
/// that is not this session's).
pub fn step_view(words: &Lexicon, step: &Step, asked_so_far: usize) -> Option<StepView> {
    words.fits(step).then(|| render(words, step, asked_so_far))
}

fn render(words: &Lexicon, step: &Step, asked_so_far: usize) -> StepView {
    match step {
        Step::Ask {
            candidate,
            expected_remaining_cost,
            steps_a_no_saves,
        } => {
            let question = candidate_question(words, *candidate);
            let explanation = match steps_a_no_saves {
                Some(steps) => with_priced_reason(&question.explanation, *steps),
                None => question.explanation,
            };
            StepView {
                next_query: Some(NextQuery {
                    state: question.state,
                    label: question.label,
                    bottleneck_in: words.analysis().bottleneck_in[*candidate].clone(),
                    expected_remaining_cost: *expected_remaining_cost,
                    asked_so_far,
                    question: question.question,
                    explanation,
                }),
                outcome: None,
            }
        }
        Step::Finished(outcome) => StepView {
            next_query: None,
            outcome: Some(outcome_view(words, outcome)),
        },
    }
}
