//! The declared approximation for where exact search is out of reach: at
//! each knowledge state it asks the question that would be best if every
//! later one followed `query_all`'s order, skipping questions that can
//! change nothing (one step of policy improvement on that baseline), under
//! the belief's `p(q | K, N)`. Its reported expected cost is that one-step
//! estimate, an upper bound on its true expected cost and never above
//! `query_all`'s; each decision costs O(|U|² · F · |maximal|) and needs no
//! memo.

use super::frame::Frame;
use super::queries::{QueryModel, TIE};
use super::query_all::in_order_cost;
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};

/// The question at an open knowledge state and the estimate of the expected
/// remaining cost; ties go to the first.
pub(super) fn choice(
    model: &QueryModel,
    belief: &Mixture,
    frame: &Frame,
    known: CandidateSet,
    denied: CandidateSet,
) -> (CandidateIndex, f64) {
    let weights = belief.class_weights(known, denied);
    let mut best = (usize::MAX, f64::INFINITY);
    for q in frame.unknown.difference(frame.inside_all) {
        let p = belief.predictive_with(&weights, q);
        let estimate = model.cost[q]
            + p * in_order_cost(model, belief, known.with(q), denied, true)
            + (1.0 - p) * in_order_cost(model, belief, known, denied.with(q), true);
        if estimate < best.1 - TIE {
            best = (q, estimate);
        }
    }
    best
}
