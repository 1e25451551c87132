//! What a step of a session gives: the next question, or how it ends, with
//! the policies for people.

use crate::behaviour::Behaviour;
use crate::product::Rule;
use crate::sets::CandidateIndex;

/// A policy for a candidate set, as state indices and action names.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyFor {
    /// The candidate set (states, in state order).
    pub subgoals: Vec<u32>,
    /// Its value.
    pub value: f64,
    /// Its rules, sorted by (state, memory).
    pub rules: Vec<Rule>,
    /// The visiting order of an ordered policy (states); `None` for the
    /// exact policy.
    pub order: Option<Vec<u32>>,
    /// How it behaves: its chance of success, its expected steps, its route.
    pub behaviour: Behaviour,
}

/// How a session ends.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// `K ∪ U ∪ S` is achievable, or, with nothing left to ask, the kept
    /// part of `K ∪ S`.
    Achievable {
        /// The policy.
        plan: PolicyFor,
        /// The "not sure" candidates it leaves out (states, in state order).
        left_out: Vec<u32>,
        /// The chance that none of them is wanted (1 when none is).
        honour_probability: f64,
    },
    /// `K` is not achievable.
    Infeasible {
        /// `K`, in state order.
        confirmed: Vec<u32>,
        /// A minimal unachievable subset of `K`.
        unachievable_core: Vec<u32>,
        /// The best policy among maximal achievable subsets of `K`.
        best_effort: Option<PolicyFor>,
    },
}

/// The next thing to do.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Ask about this candidate.
    Ask {
        /// Its index in the candidates.
        candidate: CandidateIndex,
        /// `Q(K, N, S)`.
        expected_remaining_cost: f64,
        /// Where the rule would have finished and the question is asked
        /// for its price: how many fewer expected steps the route takes
        /// after a "no".
        steps_a_no_saves: Option<f64>,
    },
    /// Finished.
    Finished(Outcome),
}
