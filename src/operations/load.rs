//! Reading a stored session for an operation: its row and answers (its
//! body is `body.rs`'s). A session of a scenario that still waits for its
//! scenario's computation shows the scenario's status, and takes the
//! scenario's start once it exists.

use sqlx::types::Json;

use super::ids::SessionId;
use super::versions::version_planner;
use crate::clock::now_millis;
use crate::conditions::DEFAULT_CONDITION;
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::{Adoption, AnswerRow, SessionRow, Started};
use crate::views::status::Status;

/// The stored session `id` and its answers; `404` for an unknown or
/// expired one.
pub(super) async fn load(
    state: &AppState,
    id: &SessionId,
) -> Result<(SessionRow, Vec<AnswerRow>), Problem> {
    let id = id.as_str();
    let (mut row, answers) = (state.store.get(id).await?)
        .filter(|(row, _)| !row.is_scenario())
        .ok_or_else(|| Problem::not_found(format!("no session {id:?}")))?;
    if let (Some(scenario), Status::Queued) = (row.scenario_id.clone(), row.status) {
        follow_scenario(state, &mut row, &scenario).await?;
    }
    settle(&mut row, now_millis());
    Ok((row, answers))
}

/// The condition of a session of a scenario: rows stored before conditions
/// are in the default one.
pub(super) fn condition_of(row: &SessionRow) -> &str {
    row.condition.as_deref().unwrap_or(DEFAULT_CONDITION)
}

/// A session of a scenario that waits for an answer past its time reads as
/// `abandoned` (it is never stored so: the time it had is).
pub(super) fn settle(row: &mut SessionRow, now: i64) {
    let waiting = row.status == Status::AwaitingAnswer && row.scenario_id.is_some();
    if waiting && row.abandons_at.is_some_and(|at| at <= now) {
        row.status = Status::Abandoned;
    }
}

/// A waiting session of `scenario`: while the scenario computes, its status
/// and progress; once computed, its start (stored, so that it is the
/// session's from now on); once failed, its failure.
async fn follow_scenario(
    state: &AppState,
    row: &mut SessionRow,
    scenario: &str,
) -> Result<(), Problem> {
    state.live.changes.follow(&row.id, scenario);
    let Some((source, _)) = state.store.get(scenario).await? else {
        return Err(Problem::not_found(format!("no session {:?}", row.id)));
    };
    match source.status {
        Status::Queued | Status::Computing => {
            let progress =
                (state.live.computations.progress(scenario)).or_else(|| source.stored_progress());
            row.status = source.status;
            row.progress = Some(Json(progress));
        }
        // A scenario's own row is never abandoned.
        Status::Failed | Status::Abandoned => {
            let failure = source.failure.clone().unwrap_or_default();
            state
                .store
                .adopt(&row.id, &Adoption::Failed(&failure))
                .await?;
            row.status = Status::Failed;
            row.failure = Some(failure);
        }
        Status::AwaitingAnswer | Status::Finished => {
            let planned = version_planner(state, scenario, condition_of(row), 0).await?;
            let start = Started {
                status: planned.status,
                options: &planned.options,
                prior_version: 0,
                step: &planned.step,
                progress: source.stored_progress(),
            };
            let warnings = &source.warnings.0;
            state
                .store
                .adopt(&row.id, &Adoption::Computed { start, warnings })
                .await?;
            row.status = planned.status;
            row.options = Json(planned.options.clone());
            row.progress = Some(Json(source.stored_progress()));
            row.prior_version = Some(0);
            row.step = Some(Json(planned.step.clone()));
            row.warnings = source.warnings.clone();
        }
    }
    Ok(())
}
