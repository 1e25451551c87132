//! Reading a stored scenario's row for an operation.

use super::ids::check_id;
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::SessionRow;

/// The stored scenario; `404` for an unknown or expired one.
pub(super) async fn load_scenario(state: &AppState, id: &str) -> Result<SessionRow, Problem> {
    check_id(id)?;
    (state.store.get(id).await?)
        .map(|(row, _)| row)
        .filter(SessionRow::is_scenario)
        .ok_or_else(|| Problem::not_found(format!("no scenario {id:?}")))
}
