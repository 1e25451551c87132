//! The strategy under a [`Mixture`] of two or more classes: the recursion
//! of [`super::exact`] with `p(q)` replaced by the posterior predictive
//! `p(q | K, N)`, and `query_all` and the lookahead with it.
//!
//! The shortcuts of the independent search do not carry over, so none is
//! taken but the one that stays exact:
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
//!
//! Ties are broken as in [`super::exact`]: the least cost, then (within
//! [`TIE`]) the highest expected final value under the same conditional
//! probabilities, then the first candidate.

use rustc_hash::FxHashMap;

use super::frame::{Frame, Status};
use super::queries::{QueryModel, StrategyTooLarge, TIE};
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};

/// The memoized exact search under a mixture.
pub(super) struct ConditionalSearch {
    costs: FxHashMap<(CandidateSet, CandidateSet), f64>,
    /// The chosen query and `W` (NaN until asked for) per knowledge state.
    choices: FxHashMap<(CandidateSet, CandidateSet), (CandidateIndex, f64)>,
    /// Classes of interchangeable candidates with more than one member,
    /// once the model is seen.
    classes: Option<Vec<CandidateSet>>,
    limit: usize,
}

impl ConditionalSearch {
    pub(super) fn new(limit: usize) -> Self {
        ConditionalSearch {
            costs: FxHashMap::default(),
            choices: FxHashMap::default(),
            classes: None,
            limit,
        }
    }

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

    /// `Q(K, N)` under the mixture.
    pub(super) fn cost(
        &mut self,
        model: &QueryModel,
        mixture: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
    ) -> Result<f64, StrategyTooLarge> {
        let frame = Frame::of(model, known, denied);
        if !matches!(frame.status, Status::Open) {
            return Ok(0.0);
        }
        let key = self.canonical(model, mixture, known, denied);
        if let Some(&cost) = self.costs.get(&key) {
            return Ok(cost);
        }
        if self.costs.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit });
        }
        let (known, denied) = key;
        let weights = mixture.class_weights(known, denied);
        let mut best = f64::INFINITY;
        for q in model.all().difference(known.union(denied)) {
            let p = mixture.predictive_with(&weights, q);
            let yes = self.cost(model, mixture, known.with(q), denied)?;
            let no = self.cost(model, mixture, known, denied.with(q))?;
            best = best.min(model.cost[q] + p * yes + (1.0 - p) * no);
        }
        self.costs.insert(key, best);
        Ok(best)
    }

    /// The query chosen at an open knowledge state.
    pub(super) fn choice<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        mixture: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<CandidateIndex, E> {
        if let Some(&(query, _)) = self.choices.get(&(known, denied)) {
            return Ok(query);
        }
        if self.choices.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let best = self.cost(model, mixture, known, denied)?;
        let weights = mixture.class_weights(known, denied);
        let mut near_best = Vec::new();
        for q in model.all().difference(known.union(denied)) {
            let p = mixture.predictive_with(&weights, q);
            let yes = self.cost(model, mixture, known.with(q), denied)?;
            let no = self.cost(model, mixture, known, denied.with(q))?;
            if model.cost[q] + p * yes + (1.0 - p) * no <= best + TIE {
                near_best.push((q, p));
            }
        }
        let query = if near_best.len() == 1 {
            near_best[0].0
        } else {
            let mut values = Vec::with_capacity(near_best.len());
            for &(q, p) in &near_best {
                values.push(self.ask_value(model, mixture, known, denied, q, p, value_of)?);
            }
            let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let first = values
                .iter()
                .position(|&v| v >= top - TIE)
                .expect("a maximum exists");
            near_best[first].0
        };
        self.choices.insert((known, denied), (query, f64::NAN));
        Ok(query)
    }

    /// `W(K, N)`.
    fn final_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        mixture: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        match Frame::of(model, known, denied).status {
            Status::Achievable(set) => return value_of(set),
            Status::Infeasible => return Ok(0.0),
            Status::Open => {}
        }
        let q = self.choice(model, mixture, known, denied, value_of)?;
        let (_, value) = self.choices[&(known, denied)];
        if !value.is_nan() {
            return Ok(value);
        }
        let p = mixture.predictive(q, known, denied);
        let value = self.ask_value(model, mixture, known, denied, q, p, value_of)?;
        if let Some(choice) = self.choices.get_mut(&(known, denied)) {
            choice.1 = value;
        }
        Ok(value)
    }

    #[allow(clippy::too_many_arguments)]
    fn ask_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        mixture: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
        q: CandidateIndex,
        p: f64,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        let yes = self.final_value(model, mixture, known.with(q), denied, value_of)?;
        let no = self.final_value(model, mixture, known, denied.with(q), value_of)?;
        Ok(p * yes + (1.0 - p) * no)
    }
}

/// The expected cost of asking in state order until finished, under the
/// mixture; with `skip_useless`, a question whose candidate is in every
/// maximal set compatible with the confirmed ones is skipped. As in
/// [`super::query_all`] the paths are gathered by compatible family, each
/// carrying its probability per class (`π[c]` times its answers'
/// factors, rescaled by the class weights at the start), which is linear,
/// so paths that meet add and the expectation stays exact.
pub(super) fn in_order_cost(
    model: &QueryModel,
    mixture: &Mixture,
    known: CandidateSet,
    denied: CandidateSet,
    skip_useless: bool,
) -> f64 {
    let words = model.maximal.len().div_ceil(64).max(1);
    let contains = |family: &[u64], j: usize| family[j / 64] & (1 << (j % 64)) != 0;
    let mut compatible = vec![0u64; words];
    for (j, &m) in model.maximal.iter().enumerate() {
        if known.is_subset(m) {
            compatible[j / 64] |= 1 << (j % 64);
        }
    }
    let mut alive: Vec<(Vec<u64>, Vec<f64>)> =
        vec![(compatible, mixture.class_weights(known, denied))];
    let mut rest = model.all().difference(known.union(denied));
    let mut expected = 0.0;
    while let Some(q) = rest.first() {
        alive.retain(|(family, _)| {
            let feasible = family.iter().any(|&w| w != 0);
            let done = (0..model.maximal.len())
                .any(|j| contains(family, j) && rest.is_subset(model.maximal[j]));
            feasible && !done
        });
        if alive.is_empty() {
            break;
        }
        rest.remove(q);
        // In order of first appearance, so the sums are deterministic.
        let mut next: Vec<(Vec<u64>, Vec<f64>)> = Vec::new();
        let mut index: FxHashMap<Vec<u64>, usize> = FxHashMap::default();
        let mut add = |family: Vec<u64>, mass: &[f64], factor: &dyn Fn(usize) -> f64| {
            let at = *index.entry(family.clone()).or_insert_with(|| {
                next.push((family, vec![0.0; mass.len()]));
                next.len() - 1
            });
            for (c, m) in mass.iter().enumerate() {
                next[at].1[c] += m * factor(c);
            }
        };
        for (family, mass) in alive {
            let useless = (0..model.maximal.len())
                .all(|j| !contains(&family, j) || model.maximal[j].contains(q));
            if skip_useless && useless {
                add(family, &mass, &|_| 1.0);
                continue;
            }
            expected += mass.iter().sum::<f64>() * model.cost[q];
            let mut yes = family.clone();
            for (j, &m) in model.maximal.iter().enumerate() {
                if !m.contains(q) {
                    yes[j / 64] &= !(1 << (j % 64));
                }
            }
            add(yes, &mass, &|c| mixture.theta[c][q]);
            add(family, &mass, &|c| 1.0 - mixture.theta[c][q]);
        }
        alive = next;
    }
    expected
}

/// The lookahead's question and estimate (see [`super::lookahead`]) under
/// the mixture.
pub(super) fn lookahead_choice(
    model: &QueryModel,
    mixture: &Mixture,
    frame: &Frame,
    known: CandidateSet,
    denied: CandidateSet,
) -> (CandidateIndex, f64) {
    let weights = mixture.class_weights(known, denied);
    let mut best = (usize::MAX, f64::INFINITY);
    for q in frame.unknown.difference(frame.inside_all) {
        let p = mixture.predictive_with(&weights, q);
        let estimate = model.cost[q]
            + p * in_order_cost(model, mixture, known.with(q), denied, true)
            + (1.0 - p) * in_order_cost(model, mixture, known, denied.with(q), true);
        if estimate < best.1 - TIE {
            best = (q, estimate);
        }
    }
    best
}
