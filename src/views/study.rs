//! The study data of a scenario (docs/api.md, Study data): one row per
//! session, or one per answer (`?shape=answers`), as NDJSON or CSV.

use serde::{Deserialize, Serialize};

use implicit_goals_core::strategy::knowledge::Answer;

use super::body::Answer as Given;
use super::policy::OutcomeView;
use super::status::Status;
use super::step::StepView;

/// One session of the study data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRow {
    /// Session id.
    pub id: String,
    /// RFC 3339.
    pub created_at: String,
    /// RFC 3339.
    pub finished_at: Option<String>,
    /// The version of the prior it was asked under.
    pub prior_version: Option<i64>,
    /// Its answers in order, with the time each arrived: every answer
    /// given, those a change replaced with `replaced_at`.
    pub answers: Vec<StudyAnswer>,
    /// The current answers that were asked, not volunteered.
    pub questions: usize,
    /// `achievable` or `infeasible`.
    pub outcome_kind: Option<String>,
    /// The subgoals its policy honours (of the best effort, when
    /// infeasible; none without one).
    pub subgoals: Vec<String>,
    /// Who joined in it (published as asked: as given, pseudonymised, or
    /// left out, then absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub participant: Option<Option<String>>,
    /// What their recruitment platform passed on.
    pub attributes: Option<serde_json::Map<String, serde_json::Value>>,
    /// The condition it was assigned.
    pub condition: String,
    /// `finished`, `abandoned`, or one in progress.
    pub status: Status,
    /// RFC 3339: when the participant consented.
    pub consented_at: Option<String>,
    /// The completion code it was shown, once finished.
    pub completion_code: Option<String>,
}

/// One answer of the study data.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StudyAnswer {
    /// The candidate and the answer, in the form it was given.
    #[serde(flatten)]
    pub given: Given,
    /// RFC 3339: when it arrived.
    pub answered_at: String,
    /// Whether it answered the question asked (`false`: volunteered).
    pub asked: bool,
    /// RFC 3339: when the question was shown (none when volunteered).
    pub asked_at: Option<String>,
    /// The person's time to answer, as their client measured it.
    pub response_ms: Option<i64>,
    /// RFC 3339: when a change replaced or withdrew it (none: it stands).
    pub replaced_at: Option<String>,
}

/// A session's outcome kind and the subgoals its policy honours.
pub fn outcome_summary(step: Option<&StepView>) -> (Option<String>, Vec<String>) {
    match step.and_then(|s| s.outcome.as_ref()) {
        Some(OutcomeView::Achievable { subgoals, .. }) => {
            (Some("achievable".to_owned()), subgoals.clone())
        }
        Some(OutcomeView::Infeasible { best_effort, .. }) => (
            Some("infeasible".to_owned()),
            best_effort
                .as_ref()
                .map_or_else(Vec::new, |b| b.subgoals.clone()),
        ),
        None => (None, Vec::new()),
    }
}

/// The CSV header of the study data, by session; with `participant`
/// unless it is left out.
pub fn session_csv_header(participant: bool) -> Vec<&'static str> {
    let mut header = vec![
        "id",
        "created_at",
        "finished_at",
        "prior_version",
        "answers",
        "questions",
        "outcome_kind",
        "subgoals",
    ];
    if participant {
        header.push("participant");
    }
    header.extend([
        "attributes",
        "condition",
        "status",
        "consented_at",
        "completion_code",
    ]);
    header
}

/// A study row as CSV fields, in [`session_csv_header`]'s order: lists and
/// objects as JSON (state ids may hold any character), absent values empty.
pub fn session_csv_fields(row: &StudyRow) -> Vec<String> {
    let mut fields = vec![
        row.id.clone(),
        row.created_at.clone(),
        row.finished_at.clone().unwrap_or_default(),
        row.prior_version.map(|v| v.to_string()).unwrap_or_default(),
        json(&row.answers),
        row.questions.to_string(),
        row.outcome_kind.clone().unwrap_or_default(),
        json(&row.subgoals),
    ];
    if let Some(participant) = &row.participant {
        fields.push(participant.clone().unwrap_or_default());
    }
    fields.extend([
        row.attributes.as_ref().map(json).unwrap_or_default(),
        row.condition.clone(),
        row.status.as_str().to_owned(),
        row.consented_at.clone().unwrap_or_default(),
        row.completion_code.clone().unwrap_or_default(),
    ]);
    fields
}

/// One answer of the study data as its own row (`?shape=answers`): the
/// tidy form R and pandas read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnswerRow {
    /// The session's id.
    pub session: String,
    /// The session's participant, published as asked (absent when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub participant: Option<Option<String>>,
    /// The session's condition.
    pub condition: String,
    /// The answer's place among the session's answers, from 0.
    pub position: usize,
    /// Candidate id.
    pub state: String,
    /// The candidate's label.
    pub label: String,
    /// `yes` or `no`.
    pub answer: String,
    /// Whether it answered the question asked.
    pub asked: bool,
    /// RFC 3339: when the question was shown (none when volunteered).
    pub asked_at: Option<String>,
    /// RFC 3339: when it arrived.
    pub answered_at: String,
    /// The person's time to answer, as their client measured it.
    pub response_ms: Option<i64>,
    /// RFC 3339: when another answer replaced it (none: it stands).
    pub replaced_at: Option<String>,
}

/// The answer rows of a study row, with each candidate's label from `label`.
pub fn answer_rows(row: &StudyRow, label: impl Fn(&str) -> String) -> Vec<AnswerRow> {
    (row.answers.iter().enumerate())
        .map(|(position, answer)| AnswerRow {
            session: row.id.clone(),
            participant: row.participant.clone(),
            condition: row.condition.clone(),
            position,
            state: answer.given.state.clone(),
            label: label(&answer.given.state),
            answer: match answer.given.answer() {
                Answer::Yes => "yes",
                Answer::No => "no",
                Answer::NotSure => "not_sure",
            }
            .to_owned(),
            asked: answer.asked,
            asked_at: answer.asked_at.clone(),
            answered_at: answer.answered_at.clone(),
            response_ms: answer.response_ms,
            replaced_at: answer.replaced_at.clone(),
        })
        .collect()
}

/// The CSV header of the study data by answer.
pub fn answer_csv_header(participant: bool) -> Vec<&'static str> {
    let mut header = vec!["session"];
    if participant {
        header.push("participant");
    }
    header.extend([
        "condition",
        "position",
        "state",
        "label",
        "answer",
        "asked",
        "asked_at",
        "answered_at",
        "response_ms",
        "replaced_at",
    ]);
    header
}

/// An answer row as CSV fields, in [`answer_csv_header`]'s order.
pub fn answer_csv_fields(row: &AnswerRow) -> Vec<String> {
    let mut fields = vec![row.session.clone()];
    if let Some(participant) = &row.participant {
        fields.push(participant.clone().unwrap_or_default());
    }
    fields.extend([
        row.condition.clone(),
        row.position.to_string(),
        row.state.clone(),
        row.label.clone(),
        row.answer.clone(),
        row.asked.to_string(),
        row.asked_at.clone().unwrap_or_default(),
        row.answered_at.clone(),
        row.response_ms.map(|ms| ms.to_string()).unwrap_or_default(),
        row.replaced_at.clone().unwrap_or_default(),
    ]);
    fields
}

/// A value's JSON text, for a CSV cell that holds a list or an object.
fn json<T: Serialize>(value: &T) -> String {
    serde_json::to_string(value).expect("study data serializes")
}
