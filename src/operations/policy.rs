//! The outcome of a finished session.

use super::body::body_of;
use super::ids::SessionId;
use super::load::load;
use super::refusals::{refuse, Needs};
use crate::problem::Problem;
use crate::state::AppState;
use crate::views::policy::OutcomeView;

/// The outcome once finished; `409` before.
pub async fn policy(state: &AppState, id: &SessionId) -> Result<OutcomeView, Problem> {
    let (row, answers) = load(state, id).await?;
    let id = id.as_str();
    let body = body_of(state, &row, &answers, None).await?;
    refuse(Needs::Policy, body.status, body.failure.as_deref())?;
    body.outcome
        .ok_or_else(|| Problem::internal(format!("session {id} is finished without an outcome")))
}
