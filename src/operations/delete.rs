//! Deleting a session.

use super::ids::check_id;
use crate::problem::Problem;
use crate::state::AppState;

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
