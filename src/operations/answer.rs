//! Answering a question: the answer is committed with the step it leads
//! to, one at a time per session, across processes.

use super::ids::check_id;
use super::load::{body_of, load, with_version_results};
use super::planners::planner_of;
use super::refusals::{refuse, Needs};
use crate::blocking::run_blocking;
use crate::clock::now_millis;
use crate::live::{KeptSession, SharedPlanner};
use crate::problem::Problem;
use crate::request::AnswerInput;
use crate::state::AppState;
use crate::store::analysis::analysis_to_json;
use crate::store::records::{AnswerRow, Recorded, RecordedAnswer, SessionRow};
use crate::views::body::SessionBody;
use crate::views::status::Status;
use crate::views::step::{step_view, StepView};
use crate::views::warnings::warning_text;
use implicit_goals_core::{FieldError, PlanError, Planner};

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
    let mut guard = state.live.locks.of(id).lock_owned().await;
    let mut stale_read_at = None;
    loop {
        match answer_once(state, id, &input, guard).await? {
            Attempt::Answered(body) => return Ok(*body),
            Attempt::Again { held, read_at } => {
                // Read from the store after a stale commit, the session has
                // moved on, unless the store disagrees with itself.
                if read_at.is_some() && read_at == stale_read_at {
                    return Err(Problem::internal(format!(
                        "session {id} is stored with another number of answers than it holds"
                    )));
                }
                stale_read_at = read_at;
                guard = held;
            }
        }
    }
}

/// What one try at an answer came to.
enum Attempt {
    Answered(Box<SessionBody>),
    /// Another process answered meanwhile: the session lock, to try again.
    Again {
        held: tokio::sync::OwnedMutexGuard<()>,
        /// The position tried, when the session was read from the store.
        read_at: Option<usize>,
    },
}

async fn answer_once(
    state: &AppState,
    id: &str,
    input: &AnswerInput,
    guard: tokio::sync::OwnedMutexGuard<()>,
) -> Result<Attempt, Problem> {
    let (row, answers, kept_planner, read) = match kept_session(state, id).await? {
        Some((row, answers, planner)) => (row, answers, planner, false),
        None => {
            let (row, answers) = load(state, id).await?;
            (row, answers, None, true)
        }
    };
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
            let body = body_of(state, &row, &answers).await?;
            keep_session(state, row, answers);
            return Ok(Attempt::Answered(Box::new(body)));
        }
        return Err(Problem::conflict(format!(
            "{:?} was already answered with is_subgoal = {}",
            input.state, previous.is_subgoal
        )));
    }
    refuse(Needs::NewAnswer, row.status, row.failure.as_deref())?;
    let planner = match kept_planner {
        Some(planner) => planner,
        None => planner_of(state, &row).await?,
    };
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
    // A session of a scenario is study data: it does not expire with
    // `--session-ttl`, and is after its scenario's time without an answer.
    // abandoned only after its scenario's time without an answer; it goes
    // at its scenario's expiry, if the scenario set one.
    let (expires_at, abandons_at) = match row.abandon_after {
        _ if row.scenario_id.is_none() => (state.settings.expiry_from_now(), None),
        after => (
            row.expires_at,
            after.map(|after| now_millis().saturating_add(after)),
        ),
    };
    let asked = (row.step.as_ref())
        .and_then(|s| s.0.next_query.as_ref())
        .is_some_and(|q| q.state == input.state);
    // A scenario's sessions share their version's planner, whose tier the
    // scenario's analysis does not record: a restored one reaches it again.
    let analysis = analysis.filter(|_| row.scenario_id.is_none());
    let recorded = RecordedAnswer {
        session: id.to_owned(),
        position: answers.len(),
        state: input.state.clone(),
        is_subgoal: input.is_subgoal,
        asked,
        status,
        step: step.clone(),
        analysis: analysis.clone(),
        warnings: warnings.clone(),
        expires_at,
        abandons_at,
        response_ms: input.response_ms,
    };
    // The commit runs in its own task that holds the session's lock: if
    // this request is dropped (timeout, client gone) while the answer waits
    // in the commit queue, the answer is still committed before any retry
    // reads the session, so the retry is a repeat (a no-op), never a
    // second insert at the same position. The task drops the kept row,
    // now older than the store's, before it lets go of the lock: this
    // request keeps the new one only if it is still there.
    let (store, live, session) = (state.store.clone(), state.live.clone(), id.to_owned());
    let (guard, recorded) = tokio::spawn(async move {
        let recorded = store.record_answer(recorded).await;
        live.kept.forget(&session);
        (guard, recorded)
    })
    .await
    .map_err(Problem::internal)?;
    match recorded? {
        Recorded::Stored => {}
        Recorded::Stale => {
            return Ok(Attempt::Again {
                held: guard,
                read_at: read.then_some(answers.len()),
            })
        }
        Recorded::Gone => return Err(Problem::not_found(format!("no session {id:?}"))),
    }
    let warnings_now = warnings.as_ref().map_or(row.warnings.0.len(), Vec::len);
    state.live.planner_in_step(id, warnings_now);
    // The session lock is held, so the stored session is this one.
    let scenario = row.scenario_id.clone();
    let mut row = row;
    let mut answers = answers;
    row.status = status;
    row.step = Some(sqlx::types::Json(step));
    row.expires_at = expires_at;
    row.abandons_at = abandons_at;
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
    let body = body_of(state, &row, &answers).await?;
    keep_session(state, row, answers);
    drop(guard);
    state.live.changes.changed(id);
    if let (Some(scenario), Status::Finished) = (&scenario, status) {
        super::refit::refit_soon(state, scenario);
        state.live.changes.changed(scenario);
    }
    Ok(Attempt::Answered(Box::new(body)))
}

/// A session as this process's last answer or read left it, unless
/// expired. The session lock is held, and every write to such a session in
/// this process (an answer, a deletion of it or its scenario) goes through
/// it or drops what is kept. Another process (PostgreSQL) may have answered
/// it since: then the answer's commit finds the session at another
/// position, what was kept is dropped, and the answer is decided again on
/// the stored session.
///
/// A session of a scenario takes its version's results. Any other comes
/// with its cached planner, or, kept whole by a read, restores one; one
/// kept without what restores a planner is read from the store once its
/// planner is no longer cached.
async fn kept_session(
    state: &AppState,
    id: &str,
) -> Result<Option<(SessionRow, Vec<AnswerRow>, Option<SharedPlanner>)>, Problem> {
    let Some(KeptSession {
        mut row,
        answers,
        restorable,
    }) = state.live.kept.get(id, now_millis())
    else {
        return Ok(None);
    };
    super::load::settle(&mut row, now_millis());
    if row.scenario_id.is_some() {
        with_version_results(state, &mut row).await?;
        return Ok(Some((row, answers, None)));
    }
    match state.live.planner(id, row.warnings.0.len()) {
        Some(planner) => Ok(Some((row, answers, Some(planner)))),
        None if restorable => Ok(Some((row, answers, None))),
        None => {
            state.live.kept.forget(id);
            Ok(None)
        }
    }
}

/// Keeps a session that awaits an answer for its next one (see
/// [`kept_session`]), without what is kept elsewhere: a scenario's
/// session without its results (its version's), any other without its
/// request and analysis (its cached planner's), so that kept rows are
/// small.
fn keep_session(state: &AppState, mut row: SessionRow, answers: Vec<AnswerRow>) {
    if row.status != Status::AwaitingAnswer {
        // A finished session is read from the store, never from an older
        // kept row.
        state.live.kept.forget(&row.id);
        return;
    }
    if row.scenario_id.is_some() {
        row.results = None;
    } else {
        row.request = String::new();
        row.analysis = None;
    }
    state.live.kept.keep(KeptSession {
        row,
        answers,
        restorable: false,
    });
}

/// Keeps a session read under its session lock for its next answer, as
/// an answer would (see [`kept_session`]), unless it is a scenario's (a
/// scenario's deletion drops its sessions' kept rows without taking their
/// locks): whole when its planner is not cached, so that the answer
/// restores the planner without reading the session again.
pub(super) fn keep_read_session(state: &AppState, row: SessionRow, answers: Vec<AnswerRow>) {
    if row.scenario_id.is_some() || row.status != Status::AwaitingAnswer {
        return;
    }
    if state.live.planner(&row.id, row.warnings.0.len()).is_some() {
        keep_session(state, row, answers);
    } else {
        state.live.kept.keep(KeptSession {
            row,
            answers,
            restorable: true,
        });
    }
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
