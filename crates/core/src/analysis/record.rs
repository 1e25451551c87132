//! What is computed before the first answer, and kept: the candidates,
//! `B0`, the maximal sets with their values, the expected costs and the
//! tier of the strategy.

use super::warnings::Warning;
use crate::sets::CandidateSet;
use crate::strategy::Tier;

/// A maximal achievable set with its value.
#[derive(Debug, Clone, PartialEq)]
pub struct MaximalSet {
    /// Its members.
    pub members: CandidateSet,
    /// `V(s0, {})` of its product, or of its ordered policy's chain.
    pub value: f64,
    /// Whether `value` is exact (`false`: an ordered policy's value).
    pub value_exact: bool,
}

/// What is computed before the first answer; enough, with the task, to
/// continue a session without recomputation.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Candidate states in state order.
    pub candidates: Vec<u32>,
    /// Human model indices per candidate.
    pub bottleneck_in: Vec<Vec<usize>>,
    /// Share of distinct human models per candidate.
    pub frequency: Vec<f64>,
    /// The determinized model (group) of each human model; recomputed on
    /// restore for analyses stored without it.
    pub human_groups: Vec<usize>,
    /// `B0`.
    pub unachievable: CandidateSet,
    /// The maximal achievable subsets of `H \ B0`.
    pub maximal_sets: Vec<MaximalSet>,
    /// `Q({}, {})` of the session's strategy.
    pub expected_cost_strategy: f64,
    /// `Q({}, {})` of `query_all`.
    pub expected_cost_query_all: f64,
    /// The expected final value under the session's strategy (the final
    /// policy's value times its honour probability, 0 where infeasible);
    /// `None` where its tree is too large to walk.
    pub expected_value: Option<f64>,
    /// Warnings found while analysing and answering, in order.
    pub warnings: Vec<Warning>,
    /// How the optimal strategy is searched (see [`Tier`]); `query_all`
    /// sessions stay at [`Tier::Exact`].
    pub tier: Tier,
}
