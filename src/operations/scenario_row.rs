//! Reading a stored scenario's row for an operation.

use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::SessionRow;

/// The stored scenario; `404` for an unknown or expired one. Its id was
/// checked where it came in ([`super::ids::SessionId`]) or read from the
/// store.
pub(super) async fn load_scenario(state: &AppState, id: &str) -> Result<SessionRow, Problem> {
    (state.store.get(id).await?)
        .map(|(row, _)| row)
        .filter(SessionRow::is_scenario)
        .ok_or_else(|| Problem::not_found(format!("no scenario {id:?}")))
}
