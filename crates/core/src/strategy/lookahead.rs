//! The declared approximation for where exact search is out of reach: at
//! each query state it asks the question that would be best if every later
//! one followed `query_all`'s order, skipping questions that can change
//! nothing (one step of policy improvement on that baseline), under the
//! belief's `p(q | K, N)` and the rate of "not sure" answers. Its reported
//! expected cost is that one-step estimate, an upper bound on its true
//! expected cost and never above `query_all`'s; each decision costs
//! O(|U|² · F · |maximal|) and needs no memo.

use super::frame::Frame;
use super::knowledge::{Answer, Knowledge};
use super::queries::{QueryModel, TIE};
use super::query_all::in_order_cost;
use crate::learning::Mixture;
use crate::sets::CandidateIndex;

/// The question at an open query state and the estimate of the expected
/// remaining cost; ties go to the first.
pub(super) fn choice(
    model: &QueryModel,
    belief: &Mixture,
    frame: &Frame,
    knowledge: Knowledge,
    rate: f64,
) -> (CandidateIndex, f64) {
    let weights = belief.class_weights(knowledge.known, knowledge.denied);
    let later = |next: Knowledge| in_order_cost(model, belief, next, rate, true);
    // Once some answers are "not sure", a question that changes no
    // compatible set still has to be asked before the session ends.
    let mut options = frame.unknown.difference(frame.inside_all);
    if options.is_empty() {
        options = frame.unknown;
    }
    let mut best = (usize::MAX, f64::INFINITY);
    for q in options {
        let p = belief.predictive_with(&weights, q);
        let mut estimate = model.cost[q]
            + (1.0 - rate)
                * (p * later(knowledge.with(q, Answer::Yes))
                    + (1.0 - p) * later(knowledge.with(q, Answer::No)));
        if rate > 0.0 {
            estimate += rate * later(knowledge.with(q, Answer::NotSure));
        }
        if estimate < best.1 - TIE {
            best = (q, estimate);
        }
    }
    best
}
