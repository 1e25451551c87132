//! Where a session is in its life, and how far its computation is.

use serde::{Deserialize, Serialize};

use implicit_goals_core::{Phase, Step};

/// Where a session is in its life (stored under the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Stored, waiting for a worker.
    Queued,
    /// A worker is computing it.
    Computing,
    /// A question is waiting for its answer.
    AwaitingAnswer,
    /// An outcome is known.
    Finished,
    /// The computation failed; see `failure`.
    Failed,
    /// A session of a scenario that had no answer for the scenario's
    /// `abandon_after`: kept as study data, it takes no more answers.
    /// Never stored: a session awaiting an answer past its time is read so.
    Abandoned,
}

impl Status {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Queued => "queued",
            Status::Computing => "computing",
            Status::AwaitingAnswer => "awaiting_answer",
            Status::Finished => "finished",
            Status::Failed => "failed",
            Status::Abandoned => "abandoned",
        }
    }

    /// The status of a computed session whose next step is `step`.
    pub fn after(step: &Step) -> Status {
        match step {
            Step::Ask { .. } => Status::AwaitingAnswer,
            Step::Finished(_) => Status::Finished,
        }
    }

    /// The status of a stored name.
    pub fn from_name(name: &str) -> Option<Status> {
        [
            Status::Queued,
            Status::Computing,
            Status::AwaitingAnswer,
            Status::Finished,
            Status::Failed,
        ]
        .into_iter()
        .find(|status| status.as_str() == name)
    }
}

/// `progress`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Progress {
    /// Current phase.
    pub phase: Phase,
    /// Steps done in it.
    pub done: usize,
    /// Steps in it.
    pub total: usize,
}
