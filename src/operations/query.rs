//! The next query and the questions of every candidate.

use super::ids::SessionId;
use std::time::Duration;

use super::load::load;
use super::planners::planner_of;
use super::read::session;
use super::refusals::{refuse, Needs};
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::steps::{StepRecord, StoredStep};
use crate::views::body::SessionBody;
use crate::views::question::{candidate_questions, CandidateQuestion};
use crate::views::status::Status;
use crate::views::step::NextQuery;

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
    id: &SessionId,
    wait: Duration,
) -> Result<NextQueryOr, Problem> {
    let mut body = session(state, id, wait).await?;
    if body.status != Status::AwaitingAnswer {
        return Ok(NextQueryOr::Session(Box::new(body)));
    }
    body.next_query
        .take()
        .map(NextQueryOr::Query)
        .ok_or_else(|| {
            Problem::internal(format!(
                "session {} awaits an answer without a query",
                id.as_str()
            ))
        })
}

/// Why a finished or failed session has no query (a `409`).
pub fn no_query(body: &SessionBody) -> Problem {
    match refuse(Needs::Query, body.status, body.failure.as_deref()) {
        Err(problem) => problem,
        Ok(()) => Problem::internal(format!("session {} has a query", body.id)),
    }
}

/// Every candidate with the question and explanation a person would be
/// asked (docs/api.md, Questions); `409` until computed.
pub async fn questions(
    state: &AppState,
    id: &SessionId,
) -> Result<Vec<CandidateQuestion>, Problem> {
    let (row, _) = load(state, id).await?;
    refuse(Needs::Candidates, row.status, row.failure.as_deref())?;
    let words = planner_of(state, &row).await?.words;
    let priced = match row.step.as_ref().map(|s| &s.0) {
        Some(StoredStep::Record(StepRecord::Ask {
            candidate,
            steps_a_no_saves: Some(steps),
            ..
        })) => Some((*candidate, *steps)),
        _ => None,
    };
    Ok(candidate_questions(&words, priced))
}
