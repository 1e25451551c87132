//! The limits a product computation can hit: its budget of states and its
//! deadline, looked at every so often.

/// A product computation hit one of its limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum BudgetExceeded {
    /// The product grew past its budget of states.
    #[error("the product model exceeds {0} states")]
    States(usize),
    /// The deadline passed.
    #[error("the computation ran out of time")]
    Deadline,
}

/// How many states pass between two looks at the clock.
pub const CLOCK_EVERY: usize = 4096;

/// `Err(Deadline)` once `deadline` has passed.
pub fn check_deadline(deadline: Option<std::time::Instant>) -> Result<(), BudgetExceeded> {
    match deadline {
        Some(d) if std::time::Instant::now() > d => Err(BudgetExceeded::Deadline),
        _ => Ok(()),
    }
}
