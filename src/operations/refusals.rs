//! The `409`s: which status keeps each operation from what it needs, and
//! what it says then.

use crate::problem::Problem;
use crate::views::status::Status;

/// What an operation needs of a session's status.
#[derive(Debug, Clone, Copy)]
pub(super) enum Needs {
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
pub(super) fn refuse(needs: Needs, status: Status, failure: Option<&str>) -> Result<(), Problem> {
    use Needs::*;
    let failed = || format!("the session failed: {}", failure.unwrap_or_default());
    let detail = match (needs, status) {
        (_, Status::Abandoned) => "the session was abandoned: it had no answer for longer than \
                                   its scenario allows; it is kept as study data and takes no \
                                   more answers"
            .to_owned(),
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

/// The `503` of a store that holds its maximum of sessions.
pub(super) fn full(state: &crate::state::AppState) -> Problem {
    Problem::unavailable(format!(
        "the service holds its maximum of {} sessions; delete finished ones or try again once \
         older ones expire",
        state.settings.max_sessions
    ))
}

/// The `422` of an idempotency key used before with another body; `what`
/// the key would have created.
pub(super) fn key_reused(what: &str) -> Problem {
    // The pointer "" is the whole body: it is what differs.
    Problem::invalid(vec![implicit_goals_core::FieldError::new(
        "",
        format!(
            "this Idempotency-Key was used with another body in the last 24 hours; use a new \
             key for a new {what}"
        ),
    )])
}
