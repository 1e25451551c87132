//! What goes into the store and comes out of it: rows, the writes of a
//! computation and of an answer, what an insert or an answer did, the
//! changes the database announces, and how a status is stored.

use super::error::StoreError;
use sqlx::types::Json;
use sqlx::FromRow;

use super::columns::{stored_by_name, Named};
use super::steps::{StepRecord, StoredStep};

use crate::conditions::BlockOrder;
use crate::request::AnswerChange;
use crate::views::body::Answer as Given;
use crate::views::results::ResultsView;
use crate::views::status::{Progress, Status};
use crate::views::study::StudyAnswer;
use implicit_goals_core::strategy::knowledge::Answer;

/// A stored session.
#[derive(Debug, Clone, FromRow)]
pub struct SessionRow {
    /// Public id.
    pub id: String,
    /// RFC 3339.
    pub created_at: String,
    /// Status.
    pub status: Status,
    /// The request body as received.
    pub request: String,
    /// The options echo.
    pub options: Json<serde_json::Value>,
    /// Warnings, in words.
    pub warnings: Json<Vec<String>>,
    /// Last stored progress (rows may hold a JSON `null`).
    pub progress: Option<Json<Option<Progress>>>,
    /// The planner's analysis, in [`super::analysis`]'s format.
    pub analysis: Option<String>,
    /// The results in words, as rows written before steps were stored as
    /// records hold them; none in the rows written now (the results are
    /// rendered from the session's analysis).
    pub results: Option<Json<ResultsView>>,
    /// The current step.
    pub step: Option<Json<StoredStep>>,
    /// Why it failed.
    pub failure: Option<String>,
    /// When it expires, in milliseconds since the Unix epoch (none: never).
    pub expires_at: Option<i64>,
    /// A session's or a scenario's.
    pub kind: RowKind,
    /// The scenario a session was started from.
    pub scenario_id: Option<String>,
    /// The version of its scenario's prior a session asks under.
    pub prior_version: Option<i64>,
    /// The name it was given.
    pub name: Option<String>,
    /// Who joined a scenario in it.
    pub participant: Option<String>,
    /// When a session of a scenario counts as abandoned unless answered
    /// (milliseconds since the Unix epoch).
    pub abandons_at: Option<i64>,
    /// Milliseconds without an answer after which it is abandoned.
    pub abandon_after: Option<i64>,
    /// RFC 3339: when a scenario was closed to joins.
    pub closed_at: Option<String>,
    /// The condition of its scenario a session is in (none in rows stored
    /// before conditions: the default one).
    pub condition: Option<String>,
    /// How many changes its answers have had (answers given, changed or
    /// withdrawn): the position of its next answer, and on PostgreSQL the
    /// count an answer is committed against. Read where answers are.
    #[sqlx(default)]
    pub answer_count: i64,
}

#[cfg(test)]
impl SessionRow {
    /// A session `id` awaiting an answer, with nothing else stored: what
    /// unit tests fill in.
    pub fn blank(id: &str) -> Self {
        SessionRow {
            id: id.to_owned(),
            created_at: String::new(),
            status: Status::AwaitingAnswer,
            request: String::new(),
            options: sqlx::types::Json(serde_json::Value::Null),
            warnings: sqlx::types::Json(Vec::new()),
            progress: None,
            analysis: None,
            results: None,
            step: None,
            failure: None,
            expires_at: None,
            kind: RowKind::Session,
            scenario_id: None,
            prior_version: None,
            name: None,
            participant: None,
            abandons_at: None,
            condition: None,
            abandon_after: None,
            closed_at: None,
            answer_count: 0,
        }
    }
}

/// What a row of the sessions table is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// A session, on its own or of a scenario.
    Session,
    /// A scenario.
    Scenario,
}

impl Named for RowKind {
    const WHAT: &'static str = "row kind";

    fn name(&self) -> &'static str {
        match self {
            RowKind::Session => "session",
            RowKind::Scenario => "scenario",
        }
    }

    fn from_name(name: &str) -> Option<Self> {
        [RowKind::Session, RowKind::Scenario]
            .into_iter()
            .find(|kind| kind.name() == name)
    }
}

impl SessionRow {
    /// Whether the row is a scenario's.
    pub fn is_scenario(&self) -> bool {
        self.kind == RowKind::Scenario
    }

    /// The last stored progress.
    pub fn stored_progress(&self) -> Option<Progress> {
        self.progress.as_ref().and_then(|p| p.0)
    }
}

/// A session row with its answers as a JSON array of `[state, is_subgoal]`
/// (`null`: not sure).
#[derive(FromRow)]
pub(super) struct StoredSession {
    #[sqlx(flatten)]
    row: SessionRow,
    answers: String,
}

impl StoredSession {
    pub(super) fn into_parts(self) -> Result<(SessionRow, Vec<AnswerRow>), StoreError> {
        let answers: Vec<(String, Option<bool>)> = serde_json::from_str(&self.answers)?;
        let answers = answers
            .into_iter()
            .map(|(state, is_subgoal)| AnswerRow {
                state,
                answer: Answer::of_is_subgoal(is_subgoal),
            })
            .collect();
        Ok((self.row, answers))
    }
}

/// A stored answer.
#[derive(Debug, Clone)]
pub struct AnswerRow {
    /// Candidate id.
    pub state: String,
    /// The answer.
    pub answer: Answer,
}

/// A claimed job.
#[derive(Debug, Clone, FromRow)]
pub struct Job {
    /// Session id.
    pub id: String,
    /// The request body.
    pub request: String,
    /// A session's or a scenario's.
    pub kind: RowKind,
}

/// What a finished computation stores.
#[derive(Debug, Clone)]
pub struct Computed {
    /// `awaiting_answer` or `finished`.
    pub status: Status,
    /// Final progress.
    pub progress: Option<Progress>,
    /// Analysis, in [`super::analysis`]'s format.
    pub analysis: String,
    /// The first step.
    pub step: StepRecord,
    /// Warnings, in words.
    pub warnings: Vec<String>,
}

/// A session to store.
#[derive(Debug, Clone)]
pub struct NewSession<'a> {
    /// Public id.
    pub id: &'a str,
    /// RFC 3339.
    pub created_at: &'a str,
    /// The request body as received.
    pub request: &'a str,
    /// The options echo.
    pub options: &'a serde_json::Value,
    /// Validation warnings, in words.
    pub warnings: &'a [String],
    /// Milliseconds since the Unix epoch; none: never expires.
    pub expires_at: Option<i64>,
    /// A session or a scenario.
    pub kind: RowKind,
    /// The given name.
    pub name: Option<&'a str>,
    /// For a session of a scenario: where it starts.
    pub of_scenario: Option<ScenarioStart<'a>>,
    /// Who joined a scenario, and what they brought.
    pub joined: Joined<'a>,
    /// A scenario's secret ([`crate::keys`]).
    pub secret: Option<&'a str>,
    /// The key that opens it: a session's session key, a scenario's first
    /// join key.
    pub key: Option<NewKey<'a>>,
}

/// Who joined a scenario in a session of it, what they brought, and the
/// scenario's rules that bind the join.
#[derive(Debug, Clone, Copy, Default)]
pub struct Joined<'a> {
    /// Milliseconds without an answer after which the session is abandoned.
    pub abandon_after: Option<i64>,
    /// Most sessions the scenario takes (a join past them stores nothing).
    pub max_sessions: Option<i64>,
    /// The participant's id, unique in the scenario.
    pub participant: Option<&'a str>,
    /// What the recruitment platform passed on (a JSON object of strings).
    pub attributes: Option<&'a serde_json::Value>,
    /// RFC 3339: when they consented.
    pub consented_at: Option<&'a str>,
}

/// A key to store with what it opens.
#[derive(Debug, Clone, Copy)]
pub struct NewKey<'a> {
    /// The hex SHA-256 of the key.
    pub digest: &'a str,
    /// What it opens.
    pub kind: KeyKind,
}

/// What a key opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyKind {
    /// A scenario's join view and joining it.
    Join,
    /// One session.
    Session,
}

impl KeyKind {
    /// Its name in the store.
    pub fn as_str(self) -> &'static str {
        match self {
            KeyKind::Join => "join",
            KeyKind::Session => "session",
        }
    }
}

impl Named for KeyKind {
    const WHAT: &'static str = "key kind";

    fn name(&self) -> &'static str {
        self.as_str()
    }

    fn from_name(name: &str) -> Option<Self> {
        [KeyKind::Join, KeyKind::Session]
            .into_iter()
            .find(|kind| kind.as_str() == name)
    }
}

/// A stored key: what it opens.
#[derive(Debug, Clone, FromRow)]
pub struct AccessRow {
    /// What it opens.
    pub kind: KeyKind,
    /// The scenario (a join key) or the session (a session key).
    pub session_id: String,
}

/// A scenario's secret and the generation of its join key.
#[derive(Clone, FromRow)]
pub struct ScenarioKeys {
    /// None for a scenario stored before it had one.
    pub secret: Option<String>,
    /// Its join key's generation.
    pub join_generation: i64,
}

impl std::fmt::Debug for ScenarioKeys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The secret never goes into a log line.
        write!(f, "ScenarioKeys(generation {})", self.join_generation)
    }
}

/// Where a session of a scenario starts.
#[derive(Debug, Clone)]
pub struct ScenarioStart<'a> {
    /// The scenario.
    pub scenario_id: &'a str,
    /// Its conditions' names, in the scenario's order.
    pub conditions: &'a [String],
    /// Each condition's computed start, in the same order, or none while
    /// the scenario computes (the session is stored `queued` and takes its
    /// condition's start later, [`Adoption`]).
    pub starts: Option<Vec<Started<'a>>>,
    /// How joins are assigned to conditions: none for a scenario of one.
    pub assignment: Option<Assignment>,
}

/// How the store assigns a join to a condition.
#[derive(Debug, Clone)]
pub struct Assignment {
    /// The scenario's permuted blocks.
    pub order: BlockOrder,
    /// Whether a join after an abandoned session takes its condition first.
    pub replace_abandoned: bool,
}

/// A computed start: what a session of a computed scenario holds at once.
#[derive(Debug, Clone)]
pub struct Started<'a> {
    /// `awaiting_answer` or `finished`.
    pub status: Status,
    /// The options echo of its condition.
    pub options: &'a serde_json::Value,
    /// The version of the scenario's prior; the results under it are the
    /// version's, not stored with the session.
    pub prior_version: i64,
    /// The first step under it.
    pub step: &'a StoredStep,
    /// The scenario computation's last progress.
    pub progress: Option<Progress>,
}

/// What a session of a scenario takes once its scenario's computation ended.
#[derive(Debug, Clone)]
pub enum Adoption<'a> {
    /// The scenario's start, under its declared prior (version 0).
    Computed {
        /// The start.
        start: Started<'a>,
        /// The scenario's warnings.
        warnings: &'a [String],
    },
    /// The scenario's failure.
    Failed(&'a str),
}

/// Which sessions of a scenario study data holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyStatuses {
    /// Finished ones only (stats and fits).
    Finished,
    /// Finished and abandoned ones: what the study has of its people.
    Ended,
    /// Every one, those in progress too.
    All,
}

impl StudyStatuses {
    /// Its number in the store's query.
    pub fn code(self) -> i64 {
        match self {
            StudyStatuses::Finished => 0,
            StudyStatuses::Ended => 1,
            StudyStatuses::All => 2,
        }
    }
}

/// A session of a scenario, for study data, stats and fits.
#[derive(Debug, Clone, FromRow)]
pub struct StudyRecord {
    /// Its place in the sessions table (the cursor of the study data).
    pub seq: i64,
    /// Public id.
    pub id: String,
    /// Its stored status.
    pub status: Status,
    /// RFC 3339.
    pub created_at: String,
    /// RFC 3339.
    pub finished_at: Option<String>,
    /// The version of the prior it was asked under.
    pub prior_version: Option<i64>,
    /// Its given name.
    pub name: Option<String>,
    /// Its condition (none in rows stored before conditions).
    pub condition: Option<String>,
    /// Its step (its outcome, once finished).
    pub step: Option<Json<StoredStep>>,
    /// Who joined in it.
    pub participant: Option<String>,
    /// What they brought (a JSON object of strings, as text).
    pub attributes: Option<String>,
    /// RFC 3339: when they consented.
    pub consented_at: Option<String>,
    /// When it is abandoned unless answered (milliseconds since the epoch).
    pub abandons_at: Option<i64>,
    /// Its answers in order, as a JSON array of
    /// `[state, is_subgoal, answered_at, asked, asked_at, response_ms,
    /// replaced_at]`.
    pub answers: String,
}

impl StudyRecord {
    /// Its answers in order.
    pub fn timed_answers(&self) -> Result<Vec<StudyAnswer>, StoreError> {
        type Stored = (
            String,
            Option<bool>,
            String,
            Option<bool>,
            Option<String>,
            Option<i64>,
            Option<String>,
        );
        let raw: Vec<Stored> = serde_json::from_str(&self.answers)?;
        Ok(raw
            .into_iter()
            .map(
                |(state, is_subgoal, answered_at, asked, asked_at, response_ms, replaced_at)| {
                    StudyAnswer {
                        given: Given::of(&state, Answer::of_is_subgoal(is_subgoal)),
                        answered_at,
                        asked: asked.unwrap_or(true),
                        asked_at,
                        response_ms,
                        replaced_at,
                    }
                },
            )
            .collect())
    }
}

/// A stored version of a scenario's learned prior.
#[derive(Debug, Clone, FromRow)]
pub struct PriorRow {
    /// From 1.
    pub version: i64,
    /// How many finished sessions (of every condition) it was fitted on.
    pub sessions_used: i64,
    /// `{"classes", "log_likelihood", "bic"}` (JSON text).
    pub prior: String,
}

/// How many sessions a scenario has, and how many of them finished.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, FromRow)]
pub struct SessionCounts {
    /// All its sessions.
    pub sessions: i64,
    /// Its finished sessions.
    pub finished: i64,
    /// Its abandoned sessions: without an answer past their time.
    pub abandoned: i64,
}

/// What [`super::Store::insert`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Inserted {
    /// Stored the new session, in its scenario's condition `condition` (0
    /// for a session of no scenario).
    New {
        /// The condition's place in its scenario's list.
        condition: usize,
    },
    /// The key was used for this session with the same body.
    Repeat(String),
    /// The participant joined this session of the scenario before.
    Rejoined(String),
    /// The scenario was closed: it takes no more joins.
    Closed,
    /// The scenario has as many sessions as it takes.
    ScenarioFull,
    /// The key was used with another body.
    KeyReused,
    /// The store holds its maximum of sessions.
    Full,
}

/// An answer to store with the step it leads to.
#[derive(Debug, Clone)]
pub struct RecordedAnswer {
    /// The session.
    pub session: String,
    /// The session's count of changes to its answers before it.
    pub position: usize,
    /// Candidate id.
    pub state: String,
    /// What it does to the answers about the candidate.
    pub change: AnswerChange,
    /// Whether it answered the question asked (not volunteered).
    pub asked: bool,
    /// The session's status after it.
    pub status: Status,
    /// The step after it.
    pub step: StepRecord,
    /// The analysis, when taking the step changed it.
    pub analysis: Option<String>,
    /// All of the session's warnings, when taking the step added one.
    pub warnings: Option<Vec<String>>,
    /// The session's new expiry.
    pub expires_at: Option<i64>,
    /// When a session of a scenario is abandoned unless answered again.
    pub abandons_at: Option<i64>,
    /// The person's time to answer, as their client measured it.
    pub response_ms: Option<i64>,
    /// The scenario and condition whose tallies the session's finish
    /// moves (none for a session of its own).
    pub tallied_in: Option<TallyKey>,
}

/// A scenario's condition, whose tallies a session counts in.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct TallyKey {
    /// The scenario.
    pub scenario: String,
    /// The condition's name.
    pub condition: String,
}

impl RecordedAnswer {
    /// Where the finish it brings is tallied, with its outcome kind.
    pub(super) fn tallied_finish(&self) -> Option<(&TallyKey, &'static str)> {
        let key = self.tallied_in.as_ref()?;
        let kind = (self.status == Status::Finished)
            .then(|| self.step.ending())??
            .0;
        Some((key, kind))
    }

    /// Its effect on the session as read before it: what the stores write
    /// for it, applied to the row in memory.
    pub fn apply(&self, row: &mut SessionRow, answers: &mut Vec<AnswerRow>) {
        row.status = self.status;
        row.step = Some(sqlx::types::Json(StoredStep::Record(self.step.clone())));
        row.expires_at = self.expires_at;
        row.abandons_at = self.abandons_at;
        if let Some(analysis) = &self.analysis {
            row.analysis = Some(analysis.clone());
        }
        if let Some(warnings) = &self.warnings {
            row.warnings = sqlx::types::Json(warnings.clone());
        }
        row.answer_count += 1;
        if !matches!(self.change, AnswerChange::Add(_)) {
            answers.retain(|a| a.state != self.state);
        }
        if let Some(answer) = self.change.given() {
            answers.push(AnswerRow {
                state: self.state.clone(),
                answer,
            });
        }
    }
}

/// What [`super::Store::record_answer`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recorded {
    /// The answer is durable.
    Stored,
    /// Another process answered the session since it was read: nothing was
    /// stored; read it again and decide again.
    Stale,
    /// The session was deleted since it was read.
    Gone,
}

/// A change announced by another process (or this one) through the
/// database.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Change {
    /// A session was queued (created or given back).
    Queued(String),
    /// A stored session changed (or was deleted).
    Changed(String),
    /// The feed was interrupted: any session may have changed meanwhile.
    Missed,
}

impl Named for Status {
    const WHAT: &'static str = "session status";

    fn name(&self) -> &'static str {
        self.as_str()
    }

    fn from_name(name: &str) -> Option<Self> {
        Status::from_name(name)
    }
}

stored_by_name!(Status, RowKind, KeyKind);
