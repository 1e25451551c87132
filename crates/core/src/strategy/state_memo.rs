//! The memo of the cost recursion under a [`Mixture`] of two or more
//! classes, where `p(q | K, N)` reads every answer.
//!
//! The shortcuts of the family memo ([`super::memo`]) do not carry over,
//! so none is taken but the one that stays exact:
//! - an answer about a candidate in every compatible maximal set changes
//!   no status but does change the class weights, so it can make later
//!   questions cheaper: every unknown candidate is a question;
//! - `Q` depends on `(K, N)` itself (the class weights read every answer),
//!   not only on the compatible family, so costs are memoized per
//!   knowledge state;
//! - the `B0`-first reduction rests on independent, equal priors and is
//!   not used;
//! - candidates in the same maximal sets, with the same cost and the same
//!   `θ` in every class, are interchangeable in the whole problem, so a
//!   knowledge state is memoized with each such class's confirmed members
//!   moved to its first members and its denied ones to the next: the
//!   permutation maps one search tree onto the other with the same
//!   predictive at every node.

use rustc_hash::FxHashMap;

use super::frame::{Frame, Standing};
use super::queries::{QueryModel, StrategyTooLarge};
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};

/// Costs per canonical knowledge state.
#[derive(Default)]
pub(super) struct StateMemo {
    costs: FxHashMap<(CandidateSet, CandidateSet), f64>,
    /// Classes of interchangeable candidates with more than one member,
    /// once the model is seen.
    classes: Option<Vec<CandidateSet>>,
}

impl StateMemo {
    pub(super) fn memo_len(&self) -> usize {
        self.costs.len()
    }

    fn canonical(
        &mut self,
        model: &QueryModel,
        mixture: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
    ) -> (CandidateSet, CandidateSet) {
        let classes = self.classes.get_or_insert_with(|| {
            let mut classes: Vec<CandidateSet> = Vec::new();
            for c in 0..model.num_candidates {
                let same = |d: CandidateIndex| {
                    model.cost[d] == model.cost[c]
                        && mixture.same_theta(d, c)
                        && model.maximal.iter().all(|m| m.contains(d) == m.contains(c))
                };
                match classes
                    .iter_mut()
                    .find(|members| same(members.first().expect("nonempty")))
                {
                    Some(members) => members.insert(c),
                    None => classes.push(CandidateSet::single(c)),
                }
            }
            classes.retain(|members| members.len() > 1);
            classes
        });
        let (mut known, mut denied) = (known, denied);
        for &members in classes.iter() {
            let (k, n) = (
                known.intersection(members).len(),
                denied.intersection(members).len(),
            );
            known = known.difference(members);
            denied = denied.difference(members);
            for (i, c) in members.iter().enumerate() {
                if i < k {
                    known.insert(c);
                } else if i < k + n {
                    denied.insert(c);
                }
            }
        }
        (known, denied)
    }

    /// `Q(K, N)` under the mixture, with a budget of `limit` entries.
    pub(super) fn cost(
        &mut self,
        model: &QueryModel,
        mixture: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
        limit: usize,
    ) -> Result<f64, StrategyTooLarge> {
        let frame = Frame::of(model, known, denied);
        if !matches!(frame.standing, Standing::Open) {
            return Ok(0.0);
        }
        let key = self.canonical(model, mixture, known, denied);
        if let Some(&cost) = self.costs.get(&key) {
            return Ok(cost);
        }
        if self.costs.len() >= limit {
            return Err(StrategyTooLarge { limit });
        }
        let (known, denied) = key;
        let weights = mixture.class_weights(known, denied);
        let mut best = f64::INFINITY;
        for q in model.all().difference(known.union(denied)) {
            let p = mixture.predictive_with(&weights, q);
            let yes = self.cost(model, mixture, known.with(q), denied, limit)?;
            let no = self.cost(model, mixture, known, denied.with(q), limit)?;
            best = best.min(model.cost[q] + p * yes + (1.0 - p) * no);
        }
        self.costs.insert(key, best);
        Ok(best)
    }
}
