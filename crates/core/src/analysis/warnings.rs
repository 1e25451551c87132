//! What an analysis found that its user should know, as data: the
//! service words it.

/// Why the lookahead answers instead of the exact search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LookaheadReason {
    /// More candidates are open than the exact search takes on.
    Candidates {
        /// Open candidates (see [`crate::budget::Budget::exact_candidates`]).
        open: usize,
        /// [`crate::budget::Budget::exact_candidates`].
        allowed: usize,
    },
    /// The reduced search outgrew its budget too.
    Budget {
        /// [`crate::budget::Budget::knowledge_states`].
        knowledge_states: usize,
    },
}

/// Which per-state option map an entry is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptionMap {
    /// `priors`.
    Priors,
    /// `costs`.
    Costs,
}

/// Something an analysis found that its user should know; the service
/// words it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Warning {
    /// A per-state prior or cost names a state that is not a candidate.
    UnusedEntry {
        /// The map the entry is in.
        map: OptionMap,
        /// The state id.
        id: String,
    },
    /// The full search for the optimal strategy outgrew its share of the
    /// budget: the reduced tier answers.
    ReducedStrategy {
        /// The knowledge states the full search was allowed.
        knowledge_states: usize,
    },
    /// Exact search is out of reach: the lookahead answers.
    ApproximateStrategy(LookaheadReason),
    /// The exact search for the strategy with a price on questions is out
    /// of reach: its declared approximation answers.
    ApproximatePricedStrategy {
        /// The most open candidates it takes on.
        candidates: usize,
        /// The most knowledge states it holds.
        knowledge_states: usize,
        /// The most distinct sets whose values it reads.
        values: usize,
    },
}
