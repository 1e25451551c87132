//! What the query strategy works from: the candidates' costs and priors
//! and the maximal achievable sets, the tolerance within which two costs
//! tie, and the error of a search that outgrows its budget.

use crate::sets::{CandidateIndex, CandidateSet};

/// Two expected costs (or values) closer than this are a tie.
pub const TIE: f64 = 1e-9;

/// The search grew past its budget of knowledge states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the exact query strategy needs more than {limit} knowledge states")]
pub struct StrategyTooLarge {
    /// The budget.
    pub limit: usize,
}

/// The fixed inputs of the recursion.
#[derive(Debug, Clone)]
pub struct QueryModel {
    /// Number of candidates `|H|`.
    pub num_candidates: usize,
    /// `c(q)` per candidate.
    pub cost: Vec<f64>,
    /// `p(q)` per candidate.
    pub prior: Vec<f64>,
    /// The maximal achievable sets.
    pub maximal: Vec<CandidateSet>,
}

impl QueryModel {
    /// All candidates.
    pub fn all(&self) -> CandidateSet {
        CandidateSet::full(self.num_candidates)
    }

    /// Achievable iff contained in a maximal achievable set. O(|maximal|).
    pub fn achievable(&self, set: CandidateSet) -> bool {
        self.maximal.iter().any(|&m| set.is_subset(m))
    }

    /// `B0`: candidates in no maximal set.
    pub fn unachievable(&self) -> CandidateSet {
        let covered = self
            .maximal
            .iter()
            .fold(CandidateSet::EMPTY, |c, &m| c.union(m));
        self.all().difference(covered)
    }

    /// The candidates whose cost is within [`TIE`] of nothing.
    pub fn cost_within_tie(&self) -> CandidateSet {
        (0..self.num_candidates)
            .filter(|&i| self.cost[i] <= TIE)
            .collect()
    }

    /// Whether every candidate has the same cost and the same prior: then
    /// asking every unasked `B0` candidate first is optimal (the paper's
    /// theorem), and the reduced search does so, in state order.
    pub fn is_uniform(&self) -> bool {
        let same = |v: &[f64]| v.windows(2).all(|w| w[0] == w[1]);
        same(&self.cost) && same(&self.prior)
    }

    /// Whether `a` and `b` cost the same and have the same prior.
    pub(super) fn interchangeable(&self, a: CandidateIndex, b: CandidateIndex) -> bool {
        self.cost[a] == self.cost[b] && self.prior[a] == self.prior[b]
    }
}
