//! The bounds of one computation and what happens when one is hit: its
//! budgets of product and knowledge states (cut to fit its memory), its
//! deadline, looked at every so often, and the error a product computation
//! stops with.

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

/// Budgets that keep one computation bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Product states per exact value; past them, an ordered policy
    /// answers.
    pub product_states: usize,
    /// States of an ordered policy's chain (at most `|S| · (k + 1)`) and of
    /// a product that decides achievability: the memory bound, not a speed
    /// trade-off.
    pub chain_states: usize,
    /// Memoized knowledge states per strategy.
    pub knowledge_states: usize,
    /// Product computations stop with an error after this instant.
    pub deadline: Option<std::time::Instant>,
    /// With more open candidates than this (outside `B0` and outside every
    /// maximal set's common part), the optimal strategy is not searched
    /// exactly; the declared lookahead answers instead.
    pub exact_candidates: usize,
}

/// The memory one computation may take by default.
pub const DEFAULT_COMPUTATION_MEMORY: usize = 512 << 20;

/// Product states of an exact value by default: past them, an ordered
/// policy answers (an exact product of this size takes about a tenth of a
/// second; one a hundred times larger, which the memory bound allows, takes
/// seconds while its ordered policy takes milliseconds).
pub const DEFAULT_PRODUCT_STATES: usize = 120_000;

/// Knowledge states of the exact strategy by default.
pub const DEFAULT_KNOWLEDGE_STATES: usize = 20_000_000;

/// Open candidates the exact strategy takes on by default.
pub const DEFAULT_EXACT_CANDIDATES: usize = 40;

/// Bytes one memoized knowledge state costs in the strategy's memos (key,
/// cost, choice and hash-table slack).
pub const BYTES_PER_KNOWLEDGE_STATE: usize = 64;

impl Budget {
    /// `self` with its product and knowledge-state budgets cut to what fits
    /// in `bytes` of memory.
    pub fn within_memory(self, bytes: usize) -> Budget {
        Budget {
            product_states: self
                .product_states
                .min(bytes / BYTES_PER_PRODUCT_STATE)
                .max(1),
            chain_states: self
                .chain_states
                .min(bytes / BYTES_PER_PRODUCT_STATE)
                .max(1),
            knowledge_states: self
                .knowledge_states
                .min(bytes / BYTES_PER_KNOWLEDGE_STATE)
                .max(1),
            ..self
        }
    }
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            product_states: DEFAULT_PRODUCT_STATES,
            chain_states: usize::MAX,
            knowledge_states: DEFAULT_KNOWLEDGE_STATES,
            deadline: None,
            exact_candidates: DEFAULT_EXACT_CANDIDATES,
        }
        .within_memory(DEFAULT_COMPUTATION_MEMORY)
    }
}

/// Bytes a product state costs with its share of actions and outcomes, the
/// index, and what solving it adds (regions, ranks, values, reverse edges,
/// components), measured on grid products; the memory bound divides by it.
pub const BYTES_PER_PRODUCT_STATE: usize = 220;
