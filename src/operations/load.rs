//! Reading a stored session for an operation: its row and answers, its
//! body, and its planner (the cached one, or one restored from the store).

use super::ids::check_id;
use crate::blocking::run_blocking;
use crate::clock::rfc3339_of_millis;
use crate::live::SharedPlanner;
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::analysis::restore_planner;
use crate::store::records::{AnswerRow, SessionRow};
use crate::views::body::{Answer, SessionBody, SessionRecord};

/// The stored session and its answers; `404` for an unknown or expired one.
pub(super) async fn load(
    state: &AppState,
    id: &str,
) -> Result<(SessionRow, Vec<AnswerRow>), Problem> {
    check_id(id)?;
    state
        .store
        .get(id)
        .await?
        .ok_or_else(|| Problem::not_found(format!("no session {id:?}")))
}

/// The session body of a stored session, with the progress of a computation
/// running here.
pub(super) fn body_of(state: &AppState, row: &SessionRow, answers: &[AnswerRow]) -> SessionBody {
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

/// The session's planner: the cached one, or one restored from the store.
pub(super) async fn planner_of(
    state: &AppState,
    row: &SessionRow,
) -> Result<SharedPlanner, Problem> {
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
