//! The session operations (docs/api.md), one code path each, for every face:
//! the HTTP routes and the MCP tools call these and only add their own way
//! of reading arguments and showing results.

use std::time::Duration;

use serde::Deserialize;

use crate::blocking::run_blocking;
use crate::clock::{now_rfc3339, rfc3339_of_millis};
use crate::entity_tags::entity_tag;
use crate::live::SharedPlanner;
use crate::problem::Problem;
use crate::request::{parse_session_request, AnswerInput};
use crate::session::{
    candidate_questions, options_view, step_view, Answer, CandidateQuestion, NextQuery,
    OutcomeView, SessionBody, SessionRecord, Status, StepView,
};
use crate::state::AppState;
use crate::store::analysis::{analysis_to_json, restore_planner};
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{
    AnswerRow, Inserted, NewSession, Recorded, RecordedAnswer, SessionRow,
};
use crate::warnings::{validation_warnings, warning_text};
use implicit_goals_core::{FieldError, PlanError, Planner};

/// The longest wait a client may ask for, in seconds (docs/api.md, Waiting).
pub const MAX_WAIT_SECS: f64 = 25.0;

/// Longest accepted session id.
const MAX_ID_LEN: usize = 64;

/// Rejects ids that cannot name a session (400); unknown ones are 404 later.
pub fn check_id(id: &str) -> Result<(), Problem> {
    let well_formed = !id.is_empty()
        && id.len() <= MAX_ID_LEN
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if well_formed {
        return Ok(());
    }
    let got = match id.chars().count() {
        0 => "nothing".to_owned(),
        n if n > MAX_ID_LEN => format!("{n} characters"),
        _ => format!("{id:?}"),
    };
    Err(bad_id(&got))
}

/// The 400 for a session id that is not one; `got` says what came.
pub fn bad_id(got: &str) -> Problem {
    Problem::bad_request(format!(
        "a session id has 1 to {MAX_ID_LEN} characters from [A-Za-z0-9_-], got {got}"
    ))
}

async fn load(state: &AppState, id: &str) -> Result<(SessionRow, Vec<AnswerRow>), Problem> {
    check_id(id)?;
    state
        .store
        .get(id)
        .await?
        .ok_or_else(|| Problem::not_found(format!("no session {id:?}")))
}

fn body_of(state: &AppState, row: &SessionRow, answers: &[AnswerRow]) -> SessionBody {
    let progress = state
        .live
        .progress(&row.id)
        .or_else(|| row.stored_progress());
    let record = SessionRecord {
        id: row.id.clone(),
        status: row.status,
        created_at: row.created_at.clone(),
        progress,
        options: row.options.0.clone(),
        answers: answers
            .iter()
            .map(|a| Answer {
                state: a.state.clone(),
                is_subgoal: a.is_subgoal,
            })
            .collect(),
        failure: row.failure.clone(),
        warnings: row.warnings.0.clone(),
        expires_at: row.expires_at.map(rfc3339_of_millis),
    };
    let results = row.results.as_ref().map(|r| r.0.clone());
    let step = row.step.as_ref().map(|s| s.0.clone());
    SessionBody::assemble(record, results, step)
}

/// Validates a session request (the JSON bytes of `POST /v1/sessions`),
/// stores it and queues its computation; the session as created. With an
/// idempotency key, a repeat of the same bytes gets the same session.
pub async fn create(
    state: &AppState,
    bytes: Vec<u8>,
    idempotency_key: Option<&str>,
) -> Result<SessionBody, Problem> {
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| Problem::bad_request("the body is not UTF-8"))?
        .to_owned();
    let limits = state.settings.limits;
    let body_hash = entity_tag(&bytes);
    let (request, task) = run_blocking(move || parse_session_request(&bytes, &limits))
        .await
        .map_err(Problem::internal)??;
    let mut id = uuid::Uuid::new_v4().to_string();
    let options = options_view(&task.options, request.options.as_ref());
    let warnings = validation_warnings(&task.warnings);
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: &text,
        options: &options,
        warnings: &warnings,
        expires_at: state.settings.expiry_from_now(),
    };
    let key = idempotency_key.map(|key| IdempotencyKey {
        key,
        body_hash: &body_hash,
    });
    let inserted = state
        .store
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?;
    match inserted {
        Inserted::New => state.wake.notify_one(),
        Inserted::Repeat(existing) => id = existing,
        Inserted::KeyReused => {
            // The pointer "" is the whole body: it is what differs.
            return Err(Problem::invalid(vec![FieldError::new(
                "",
                "this Idempotency-Key was used with another body in the last 24 hours; use a \
                 new key for a new session",
            )]));
        }
        Inserted::Full => {
            return Err(Problem::unavailable(format!(
                "the service holds its maximum of {} sessions; delete finished ones or try \
                 again once older ones expire",
                state.settings.max_sessions
            )))
        }
    }
    let (row, answers) = state
        .store
        .get_just_created(&id)
        .await?
        .ok_or_else(|| Problem::internal(format!("session {id} vanished after its insert")))?;
    Ok(body_of(state, &row, &answers))
}

/// A session body as sent, with its entity tag.
pub struct Snapshot {
    /// The body.
    pub body: SessionBody,
    /// Its JSON.
    pub bytes: Vec<u8>,
    /// Its entity tag.
    pub tag: String,
}

/// The session now.
pub async fn snapshot(state: &AppState, id: &str) -> Result<Snapshot, Problem> {
    let (row, answers) = load(state, id).await?;
    let body = body_of(state, &row, &answers);
    let bytes = serde_json::to_vec(&body).expect("the body serializes");
    let tag = entity_tag(&bytes);
    Ok(Snapshot { body, bytes, tag })
}

/// The session once `settled` holds for it, or once `wait` is over (or the
/// service shuts down). Woken by the session's changes, never by polling.
pub async fn hold(
    state: &AppState,
    id: &str,
    wait: Duration,
    settled: impl Fn(&Snapshot) -> bool,
) -> Result<Snapshot, Problem> {
    if wait.is_zero() {
        return snapshot(state, id).await;
    }
    let deadline = tokio::time::Instant::now() + wait;
    loop {
        // Subscribed before reading, so a change in between still wakes.
        let mut changes = state.live.watch(id);
        let now = snapshot(state, id).await?;
        if settled(&now) || tokio::time::Instant::now() >= deadline {
            return Ok(now);
        }
        // Nothing of the session is kept while held: thousands may wait.
        drop(now);
        tokio::select! {
            _ = changes.changed() => {}
            _ = tokio::time::sleep_until(deadline) => {}
            _ = state.shutdown.cancelled() => return snapshot(state, id).await,
        }
    }
}

/// Whether a session's computation has not ended yet.
pub fn is_computing(status: Status) -> bool {
    matches!(status, Status::Queued | Status::Computing)
}

/// The session, held up to `wait` while it computes.
pub async fn session(state: &AppState, id: &str, wait: Duration) -> Result<SessionBody, Problem> {
    check_id(id)?;
    let now = hold(state, id, wait, |now| !is_computing(now.body.status)).await?;
    Ok(now.body)
}

/// What asking for the next query finds.
pub enum NextQueryOr {
    /// The query to put to the user.
    Query(NextQuery),
    /// No query: the session computes, is finished or failed.
    Session(Box<SessionBody>),
}

/// The next query, held up to `wait` while the session computes.
pub async fn next_query(
    state: &AppState,
    id: &str,
    wait: Duration,
) -> Result<NextQueryOr, Problem> {
    let mut body = session(state, id, wait).await?;
    if body.status != Status::AwaitingAnswer {
        return Ok(NextQueryOr::Session(Box::new(body)));
    }
    body.next_query
        .take()
        .map(NextQueryOr::Query)
        .ok_or_else(|| Problem::internal(format!("session {id} awaits an answer without a query")))
}

/// Why a finished or failed session has no query (a `409`).
pub fn no_query(body: &SessionBody) -> Problem {
    match refuse(Needs::Query, body.status, body.failure.as_deref()) {
        Err(problem) => problem,
        Ok(()) => Problem::internal(format!("session {} has a query", body.id)),
    }
}

/// What an operation needs of a session's status.
#[derive(Debug, Clone, Copy)]
enum Needs {
    /// Its candidates: computed, and not failed.
    Candidates,
    /// To take an answer, or see a repeat of one: computed, and not failed.
    Answers,
    /// To take a new answer: awaiting one.
    NewAnswer,
    /// Its next query: awaiting an answer.
    Query,
    /// Its policy: finished.
    Policy,
}

/// The `409` of an operation on a session whose status cannot give what it
/// needs, in that operation's words; `Ok` when it can.
fn refuse(needs: Needs, status: Status, failure: Option<&str>) -> Result<(), Problem> {
    use Needs::*;
    let failed = || format!("the session failed: {}", failure.unwrap_or_default());
    let detail = match (needs, status) {
        (Candidates | Policy, Status::Queued | Status::Computing) => {
            "the session is still computing".to_owned()
        }
        (Answers | NewAnswer, Status::Queued | Status::Computing) => {
            "the session is still computing; retry when it awaits an answer".to_owned()
        }
        (Candidates, Status::Failed) => "the session failed; it has no candidates".to_owned(),
        (Answers | NewAnswer, Status::Failed) => {
            "the session failed; it takes no answers".to_owned()
        }
        (Query | Policy, Status::Failed) => failed(),
        (NewAnswer, Status::Finished) => {
            "the session is finished; it takes no more answers".to_owned()
        }
        (Query, Status::Finished) => {
            "the session is finished: no query remains; GET its policy".to_owned()
        }
        (Policy, Status::AwaitingAnswer) => {
            "questions remain: answer the next query first".to_owned()
        }
        _ => return Ok(()),
    };
    Err(Problem::conflict(detail))
}

/// The session's planner: the cached one, or one restored from the store.
async fn planner_of(state: &AppState, row: &SessionRow) -> Result<SharedPlanner, Problem> {
    let warnings = row.warnings.0.len();
    if let Some(planner) = state.live.planner(&row.id, warnings) {
        return Ok(planner);
    }
    let (stored, budget) = (row.clone(), state.settings.budget);
    let planner = run_blocking(move || restore_planner(&stored, budget))
        .await
        .map_err(Problem::internal)?
        .map_err(Problem::internal)?;
    Ok(state.live.keep_planner(&row.id, planner, warnings))
}

/// Every candidate with the question and explanation a person would be
/// asked (docs/api.md, Questions); `409` until computed.
pub async fn questions(state: &AppState, id: &str) -> Result<Vec<CandidateQuestion>, Problem> {
    let (row, _) = load(state, id).await?;
    refuse(Needs::Candidates, row.status, row.failure.as_deref())?;
    let planner = planner_of(state, &row).await?;
    run_blocking(move || {
        let planner = planner
            .lock()
            .map_err(|_| Problem::internal("a planner lock was poisoned"))?;
        Ok::<_, Problem>(candidate_questions(&planner))
    })
    .await
    .map_err(Problem::internal)?
}

/// The request as it was posted (its JSON text).
pub async fn request(state: &AppState, id: &str, forms: ModelForms) -> Result<String, Problem> {
    let (row, _) = load(state, id).await?;
    match forms {
        ModelForms::AsPosted => Ok(row.request),
        ModelForms::Tabular => run_blocking(move || tabular_request(&row.request))
            .await
            .map_err(Problem::internal)?,
    }
}

/// How [`request`] shows the models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelForms {
    /// As they were posted.
    AsPosted,
    /// Those posted in another tool's form (docs/api.md, Models) in the tabular form
    /// they were read into, so that a client can draw them.
    Tabular,
}

/// A stored request with every imported model in its tabular form.
fn tabular_request(text: &str) -> Result<String, Problem> {
    use implicit_goals_core::input::SessionRequest;
    use serde_json::Value;
    let parsed: SessionRequest = crate::request::from_json(text.as_bytes())?;
    let resolved =
        implicit_goals_core::import::resolve(&parsed, &implicit_goals_core::SizeLimits::NONE)
            .map_err(Problem::invalid)?;
    let Some((resolved, origins)) = resolved else {
        return Ok(text.to_owned());
    };
    let mut request: Value = serde_json::from_str(text).map_err(Problem::internal)?;
    for (i, (origin, model)) in origins
        .iter()
        .zip(std::iter::once(&resolved.robot).chain(&resolved.humans))
        .enumerate()
    {
        if origin.is_some() {
            let slot = if i == 0 {
                &mut request["robot"]
            } else {
                &mut request["humans"][i - 1]
            };
            *slot = serde_json::to_value(model).map_err(Problem::internal)?;
        }
    }
    Ok(serde_json::to_string(&request).expect("a JSON value serializes"))
}

/// The outcome once finished; `409` before.
pub async fn policy(state: &AppState, id: &str) -> Result<OutcomeView, Problem> {
    let (row, answers) = load(state, id).await?;
    let body = body_of(state, &row, &answers);
    refuse(Needs::Policy, body.status, body.failure.as_deref())?;
    body.outcome
        .ok_or_else(|| Problem::internal(format!("session {id} is finished without an outcome")))
}

/// Deletes a session.
pub async fn delete(state: &AppState, id: &str) -> Result<(), Problem> {
    check_id(id)?;
    let lock = state.live.session_lock(id);
    let _guard = lock.lock().await;
    if !state.store.delete(id).await? {
        return Err(Problem::not_found(format!("no session {id:?}")));
    }
    state.live.forget(id);
    Ok(())
}

/// Commits an answer and takes the next step; the session after it.
/// Answers to one session are applied one at a time, whichever face
/// brought them; repeating an answer is a no-op.
///
/// In this process a lock per session serializes them. Across processes
/// (PostgreSQL), an answer is committed only at the position it was
/// decided for, under the session's row lock; when another process
/// answered first, the session is read again and the answer decided again
/// (a repeat, a conflict or the next step), as if it had come later.
pub async fn answer(
    state: &AppState,
    id: &str,
    input: AnswerInput,
) -> Result<SessionBody, Problem> {
    check_id(id)?;
    // The guard is owned so that the commit below can keep it if this
    // request is dropped.
    let mut guard = state.live.session_lock(id).lock_owned().await;
    loop {
        match answer_once(state, id, &input, guard).await? {
            Attempt::Answered(body) => return Ok(*body),
            Attempt::Again(held) => guard = held,
        }
    }
}

/// What one try at an answer came to.
enum Attempt {
    Answered(Box<SessionBody>),
    /// Another process answered meanwhile: the session lock, to try again.
    Again(tokio::sync::OwnedMutexGuard<()>),
}

async fn answer_once(
    state: &AppState,
    id: &str,
    input: &AnswerInput,
    guard: tokio::sync::OwnedMutexGuard<()>,
) -> Result<Attempt, Problem> {
    let (row, answers) = load(state, id).await?;
    refuse(Needs::Answers, row.status, row.failure.as_deref())?;
    let results = (row.results.as_ref())
        .ok_or_else(|| Problem::internal(format!("session {id} has no results")))?;
    if !results.candidates.iter().any(|c| c.state == input.state) {
        return Err(Problem::invalid(vec![FieldError::new(
            "/state",
            format!("{:?} is not a candidate of this session", input.state),
        )]));
    }
    if let Some(previous) = answers.iter().find(|a| a.state == input.state) {
        if previous.is_subgoal == input.is_subgoal {
            return Ok(Attempt::Answered(Box::new(body_of(state, &row, &answers))));
        }
        return Err(Problem::conflict(format!(
            "{:?} was already answered with is_subgoal = {}",
            input.state, previous.is_subgoal
        )));
    }
    refuse(Needs::NewAnswer, row.status, row.failure.as_deref())?;
    let planner = planner_of(state, &row).await?;
    let mut all: Vec<(String, bool)> = answers
        .iter()
        .map(|a| (a.state.clone(), a.is_subgoal))
        .collect();
    all.push((input.state.clone(), input.is_subgoal));
    let deadline = std::time::Instant::now() + state.settings.request_timeout;
    let stepped = run_blocking(move || {
        let mut planner = planner
            .lock()
            .map_err(|_| Problem::internal("a planner lock was poisoned"))?;
        next_step(&mut planner, &all, deadline)
    })
    .await
    .map_err(Problem::internal)??;
    let Stepped {
        status,
        step,
        analysis,
        new_warnings,
    } = stepped;
    let warnings = (!new_warnings.is_empty()).then(|| {
        let mut all = row.warnings.0.clone();
        all.extend(new_warnings);
        all
    });
    let expires_at = state.settings.expiry_from_now();
    let recorded = RecordedAnswer {
        session: id.to_owned(),
        position: answers.len(),
        state: input.state.clone(),
        is_subgoal: input.is_subgoal,
        status,
        step: step.clone(),
        analysis: analysis.clone(),
        warnings: warnings.clone(),
        expires_at,
    };
    // The commit runs in its own task that holds the session's lock: if
    // this request is dropped (timeout, client gone) while the answer waits
    // in the commit queue, the answer is still committed before any retry
    // reads the session, so the retry is a repeat (a no-op), never a
    // second insert at the same position.
    let store = state.store.clone();
    let (guard, recorded) = tokio::spawn(async move {
        let recorded = store.record_answer(recorded).await;
        (guard, recorded)
    })
    .await
    .map_err(Problem::internal)?;
    match recorded? {
        Recorded::Stored => {}
        Recorded::Stale => return Ok(Attempt::Again(guard)),
        Recorded::Gone => return Err(Problem::not_found(format!("no session {id:?}"))),
    }
    let warnings_now = warnings.as_ref().map_or(row.warnings.0.len(), Vec::len);
    state.live.planner_in_step(id, warnings_now);
    drop(guard);
    state.live.changed(id);
    // The session lock was held, so the stored session is this one.
    let mut row = row;
    let mut answers = answers;
    row.status = status;
    row.step = Some(sqlx::types::Json(step));
    row.expires_at = expires_at;
    if analysis.is_some() {
        row.analysis = analysis;
    }
    if let Some(warnings) = warnings {
        row.warnings = sqlx::types::Json(warnings);
    }
    answers.push(AnswerRow {
        state: input.state.clone(),
        is_subgoal: input.is_subgoal,
    });
    Ok(Attempt::Answered(Box::new(body_of(state, &row, &answers))))
}

/// What answering leads to.
struct Stepped {
    status: Status,
    step: StepView,
    /// The analysis to store when taking the step moved the planner to
    /// another strategy tier (so a restart resumes the same way).
    analysis: Option<String>,
    /// The words of the warnings that taking the step added.
    new_warnings: Vec<String>,
}

/// The step after `answers`.
fn next_step(
    planner: &mut Planner,
    answers: &[(String, bool)],
    deadline: std::time::Instant,
) -> Result<Stepped, Problem> {
    let (tier_before, warnings_before) =
        (planner.analysis().tier, planner.analysis().warnings.len());
    let mut indexed = Vec::with_capacity(answers.len());
    for (state, is_subgoal) in answers {
        let candidate = planner
            .task()
            .index
            .get(state)
            .and_then(|&s| planner.candidate_index(s))
            .ok_or_else(|| {
                Problem::internal(format!("stored answer for non-candidate {state:?}"))
            })?;
        indexed.push((candidate, *is_subgoal));
    }
    let step = planner
        .step(&indexed, Some(deadline))
        .map_err(|e| match e {
            PlanError::StrategyTooLarge(_)
            | PlanError::ProductTooLarge(_)
            | PlanError::Stopped(_) => Problem::unavailable(e.to_string()),
            other => Problem::internal(other),
        })?;
    let status = Status::after(&step);
    let analysis =
        (planner.analysis().tier != tier_before).then(|| analysis_to_json(planner.analysis()));
    let new_warnings = planner.analysis().warnings[warnings_before..]
        .iter()
        .map(warning_text)
        .collect();
    Ok(Stepped {
        status,
        step: step_view(planner, &step, answers.len()),
        analysis,
        new_warnings,
    })
}
