//! Why planning failed, from every part of the pipeline.

use super::progress::Stopped;
use crate::achievability::AchievabilityError;
use crate::budget::BudgetExceeded;
use crate::sets::MAX_CANDIDATES;
use crate::strategy::queries::StrategyTooLarge;

/// Why planning failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Stopped by the monitor.
    #[error(transparent)]
    Stopped(#[from] Stopped),
    /// Too many candidates for set masks.
    #[error("{0} candidates; at most {MAX_CANDIDATES} are supported")]
    TooManyCandidates(usize),
    /// A product model outgrew its budget of states.
    #[error("the product model exceeds {0} states")]
    ProductTooLarge(usize),
    /// Past the product budget, no visiting order made a set achievable.
    #[error("{0}")]
    NoOrder(String),
    /// The strategy search outgrew its budget.
    #[error(transparent)]
    StrategyTooLarge(#[from] StrategyTooLarge),
    /// A human model reaches no goal (validation prevents this).
    #[error("no goal is reachable in human model {0}")]
    HumanUnreachable(usize),
    /// The empty set is not achievable in the robot model.
    #[error("the robot model cannot reach a goal in this achievement mode")]
    RobotUnachievable,
    /// An internal consistency check failed.
    #[error("internal check failed: {0}")]
    Internal(String),
}

impl From<AchievabilityError> for PlanError {
    fn from(e: AchievabilityError) -> Self {
        match e {
            AchievabilityError::TooLarge(BudgetExceeded::States(limit)) => {
                PlanError::ProductTooLarge(limit)
            }
            AchievabilityError::TooLarge(BudgetExceeded::Deadline) => {
                PlanError::Stopped(Stopped("the computation exceeded its time budget".into()))
            }
            AchievabilityError::PolicyCheck(p) => PlanError::Internal(p.to_string()),
            e @ AchievabilityError::NoOrder { .. } => PlanError::NoOrder(e.to_string()),
        }
    }
}
