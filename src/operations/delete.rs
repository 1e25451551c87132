//! Deleting a session, or a scenario with all its sessions.

use super::ids::SessionId;
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::RowKind;

/// Deletes a session.
pub async fn delete(state: &AppState, id: &SessionId) -> Result<(), Problem> {
    let id = id.as_str();
    let lock = state.live.locks.of(id);
    let _guard = lock.lock().await;
    if !state.store.delete(id, RowKind::Session).await? {
        return Err(Problem::not_found(format!("no session {id:?}")));
    }
    state.live.forget(id);
    Ok(())
}

/// Deletes a scenario, its sessions and the versions of its prior; a
/// computation of it stops and stores nothing.
pub async fn delete_scenario(state: &AppState, id: &SessionId) -> Result<(), Problem> {
    let id = id.as_str();
    if !state.store.delete(id, RowKind::Scenario).await? {
        return Err(Problem::not_found(format!("no scenario {id:?}")));
    }
    state.live.forget(id);
    state.live.kept.forget_sessions_of(id);
    state.versions.forget(id);
    state.keys.forget_joins(id);
    Ok(())
}
