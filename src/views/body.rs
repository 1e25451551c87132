//! The session body (docs/api.md, The session body), assembled in one place
//! for the API and the CLI.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use implicit_goals_core::strategy::knowledge::Answer as CoreAnswer;

use super::policy::OutcomeView;
use super::results::{CandidateView, ExpectedCost, MaximalSetView, ResultsView};
use super::status::{Progress, Status};
use super::step::{NextQuery, StepView};

/// One entry of `answers`, in the form it was given: `{"state",
/// "is_subgoal"}` or `{"state", "not_sure": true}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Answer {
    /// Candidate id.
    pub state: String,
    /// A sure answer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub is_subgoal: Option<bool>,
    /// `true` for "not sure".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_sure: Option<bool>,
}

impl Answer {
    /// The answer it gives.
    pub fn answer(&self) -> CoreAnswer {
        CoreAnswer::of_is_subgoal(self.is_subgoal)
    }

    /// The entry of `answer` about `state`.
    pub fn of(state: &str, answer: CoreAnswer) -> Answer {
        Answer {
            state: state.to_owned(),
            is_subgoal: answer.is_subgoal(),
            not_sure: (answer == CoreAnswer::NotSure).then_some(true),
        }
    }
}

/// Where a finished session of a scenario sends its participant.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompletionView {
    /// The scenario's URL template with the participant and the session
    /// put in (URL-encoded), or none.
    pub url: Option<String>,
    /// The scenario's completion code, or none.
    pub code: Option<String>,
}

/// The session body, every field always present but `show_drawing` and
/// `session_key`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionBody {
    /// Session id.
    pub id: String,
    /// Status.
    pub status: Status,
    /// RFC 3339.
    pub created_at: String,
    /// Progress of the computation.
    pub progress: Option<Progress>,
    /// Resolved options.
    pub options: serde_json::Value,
    /// `candidates`.
    pub candidates: Option<Vec<CandidateView>>,
    /// `unachievable`.
    pub unachievable: Option<Vec<String>>,
    /// `maximal_sets`.
    pub maximal_sets: Option<Vec<MaximalSetView>>,
    /// `expected_cost`.
    pub expected_cost: Option<ExpectedCost>,
    /// Answers in the order received.
    pub answers: Vec<Answer>,
    /// The open question.
    pub next_query: Option<NextQuery>,
    /// The outcome.
    pub outcome: Option<OutcomeView>,
    /// Why the computation failed.
    pub failure: Option<String>,
    /// Validation and analysis warnings.
    pub warnings: Vec<String>,
    /// RFC 3339: when the session will be deleted unless answered again;
    /// `null`: never.
    pub expires_at: Option<String>,
    /// The scenario it was started from.
    pub scenario: Option<String>,
    /// The version of the scenario's prior it asks under.
    pub prior_version: Option<i64>,
    /// The scenario's condition it is in (`null` for a session of no
    /// scenario).
    pub condition: Option<String>,
    /// Where a finished session of a scenario with a completion sends its
    /// participant (`null` before it finishes, or without one).
    pub completion: Option<CompletionView>,
    /// `true` in a session of a scenario whose participants see the
    /// drawing; absent otherwise.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub show_drawing: bool,
    /// The key that opens this session alone: only in the response that
    /// creates or resumes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub session_key: Option<String>,
}

/// What a session body holds besides its computed results and step.
#[derive(Debug, Clone)]
pub struct SessionRecord {
    /// Session id.
    pub id: String,
    /// Status.
    pub status: Status,
    /// RFC 3339.
    pub created_at: String,
    /// Progress of the computation.
    pub progress: Option<Progress>,
    /// The options echo ([`super::options::options_view`]).
    pub options: Value,
    /// Answers in the order received.
    pub answers: Vec<Answer>,
    /// Why the computation failed.
    pub failure: Option<String>,
    /// Validation and analysis warnings, in words.
    pub warnings: Vec<String>,
    /// RFC 3339 expiry.
    pub expires_at: Option<String>,
    /// The scenario it was started from.
    pub scenario: Option<String>,
    /// The version of the scenario's prior it asks under.
    pub prior_version: Option<i64>,
    /// The scenario's condition it is in.
    pub condition: Option<String>,
    /// Where it sends its participant once finished.
    pub completion: Option<CompletionView>,
    /// Whether its participant sees the drawing.
    pub show_drawing: bool,
}

impl SessionBody {
    /// The one place a body is put together, for the API and the CLI.
    pub fn assemble(
        record: SessionRecord,
        results: Option<ResultsView>,
        step: Option<StepView>,
    ) -> SessionBody {
        let (next_query, outcome) = step.map_or((None, None), |s| (s.next_query, s.outcome));
        let (candidates, unachievable, maximal_sets, expected_cost) = match results {
            Some(r) => (
                Some(r.candidates),
                Some(r.unachievable),
                Some(r.maximal_sets),
                Some(r.expected_cost),
            ),
            None => (None, None, None, None),
        };
        SessionBody {
            id: record.id,
            status: record.status,
            created_at: record.created_at,
            progress: record.progress,
            options: record.options,
            candidates,
            unachievable,
            maximal_sets,
            expected_cost,
            answers: record.answers,
            next_query,
            outcome,
            failure: record.failure,
            warnings: record.warnings,
            expires_at: record.expires_at,
            scenario: record.scenario,
            prior_version: record.prior_version,
            condition: record.condition,
            completion: record.completion,
            show_drawing: record.show_drawing,
            session_key: None,
        }
    }
}
