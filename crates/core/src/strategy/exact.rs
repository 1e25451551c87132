//! The exact strategy under a belief: the expected-cost recursion and its
//! tie-breaks.
//!
//! `Q(K,N) = min_q c(q) + p Q(K+q, N) + (1-p) Q(K, N+q)`, `p = p(q | K, N)`,
//! `Q = 0` where finished. `W(K,N)` is the expected value of the final
//! policy under the chosen queries (the value of `K ∪ U` when achievable, 0
//! when infeasible). The chosen query has the least cost; among costs
//! within [`TIE`] of it the highest `W`; among those (within [`TIE`]) the
//! first candidate. `W` is only computed where costs tie, so most finished
//! sets never need their value, and is memoized per `(K, N)`, only where
//! asked for.
//!
//! Costs come from the memo the belief needs. With one class (an
//! independent prior) `p` never reads the answers, so `Q` depends on the
//! compatible family alone ([`super::memo`]), a candidate in every
//! compatible maximal set is no question, and the reduced tier's
//! `B0`-first reduction holds under uniform costs and priors. Under a
//! mixture of more, every answer moves the class weights, so costs are
//! memoized per knowledge state ([`super::state_memo`]) and every unknown
//! candidate is a question.

use rustc_hash::FxHashMap;

use super::frame::{Frame, Standing};
use super::memo::Memo;
use super::queries::{QueryModel, StrategyTooLarge, TIE};
use super::state_memo::StateMemo;
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};

/// The choice and tie-break value at one knowledge state, once asked for.
#[derive(Debug, Clone, Copy)]
struct Choice {
    /// The chosen query.
    query: CandidateIndex,
    /// `W(K, N)` (NaN until asked for).
    value: f64,
}

/// Where the costs are memoized.
enum Costs {
    /// Per compatible family: one class.
    Families(Memo),
    /// Per knowledge state: a mixture of more.
    States(StateMemo),
}

/// The memoized exact search, full or reduced (see [`super::Tier`]).
///
/// With one class, the `model` passed to it must carry the class's `θ` as
/// its prior (the family memo reads it there); under a mixture its prior is
/// not read.
pub(super) struct ExactSearch {
    costs: Costs,
    choices: FxHashMap<(CandidateSet, CandidateSet), Choice>,
    limit: usize,
    reduced: bool,
}

impl ExactSearch {
    /// A search under `belief` with a budget of `limit` memoized knowledge
    /// states; with `reduced` and one class, the `B0`-first reduction.
    pub(super) fn new(limit: usize, reduced: bool, belief: &Mixture) -> Self {
        let independent = belief.classes() == 1;
        ExactSearch {
            costs: if independent {
                Costs::Families(Memo::default())
            } else {
                Costs::States(StateMemo::default())
            },
            choices: FxHashMap::default(),
            limit,
            reduced: reduced && independent,
        }
    }

    /// Forgets the chosen queries (the costs stay).
    pub(super) fn forget_choices(&mut self) {
        self.choices.clear();
    }

    /// Memoized cost entries so far.
    pub(super) fn memo_len(&self) -> usize {
        match &self.costs {
            Costs::Families(memo) => memo.len(),
            Costs::States(memo) => memo.memo_len(),
        }
    }

    /// `Q(K, N)`.
    pub(super) fn cost(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
    ) -> Result<f64, StrategyTooLarge> {
        match &mut self.costs {
            Costs::Families(memo) => {
                let b0_first = self.reduced && model.is_uniform();
                memo.cost(model, known, denied, self.limit, b0_first)
            }
            Costs::States(memo) => memo.cost(model, belief, known, denied, self.limit),
        }
    }

    /// The candidates worth comparing at `(K, N)`. Under a mixture, every
    /// unknown one. With one class only the maximal sets that contain `K`
    /// matter; an unknown candidate in all of them changes no status
    /// whatever the answer, so asking it only adds `c(q)` to `Q(K, N)`: it
    /// competes only where that is within the tie (then on the final
    /// value, as in the full recursion), and not at all with the
    /// reduction, which asks the first unknown candidate in none of them
    /// alone under uniform costs and priors.
    fn options(&self, model: &QueryModel, frame: &Frame) -> CandidateSet {
        if matches!(self.costs, Costs::States(_)) {
            return frame.unknown;
        }
        let excluded = frame.unknown.difference(frame.inside_any);
        if self.reduced && !excluded.is_empty() && model.is_uniform() {
            return excluded.lowest();
        }
        let worth = frame.unknown.difference(frame.inside_all);
        if self.reduced {
            return worth;
        }
        let free = frame.unknown.intersection(frame.inside_all);
        worth.union(free.intersection(model.cost_within_tie()))
    }

    /// Whether `q` ties with an earlier near-best `p` for certain: with one
    /// class, candidates in no compatible maximal set never enter a final
    /// set, so two of them with the same cost and prior have the same `W`,
    /// and the first in state order wins their tie.
    fn shadowed(
        &self,
        model: &QueryModel,
        frame: &Frame,
        near_best: &[CandidateIndex],
        q: CandidateIndex,
    ) -> bool {
        let excluded = frame.unknown.difference(frame.inside_any);
        matches!(self.costs, Costs::Families(_))
            && excluded.contains(q)
            && (near_best.iter()).any(|&p| excluded.contains(p) && model.interchangeable(p, q))
    }

    fn ask_cost(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        (known, denied): (CandidateSet, CandidateSet),
        q: CandidateIndex,
        p: f64,
    ) -> Result<f64, StrategyTooLarge> {
        let yes = self.cost(model, belief, known.with(q), denied)?;
        let no = self.cost(model, belief, known, denied.with(q))?;
        Ok(model.cost[q] + p * yes + (1.0 - p) * no)
    }

    /// The query chosen at an open knowledge state.
    pub(super) fn choice<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        known: CandidateSet,
        denied: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<CandidateIndex, E> {
        if let Some(choice) = self.choices.get(&(known, denied)) {
            return Ok(choice.query);
        }
        if self.choices.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let best = self.cost(model, belief, known, denied)?;
        let frame = Frame::of(model, known, denied);
        let options = self.options(model, &frame);
        let weights = belief.class_weights(known, denied);
        let query = if options.len() == 1 {
            options.first().expect("one option")
        } else {
            let mut near_best: Vec<CandidateIndex> = Vec::new();
            for q in options {
                let p = belief.predictive_with(&weights, q);
                if !self.shadowed(model, &frame, &near_best, q)
                    && self.ask_cost(model, belief, (known, denied), q, p)? <= best + TIE
                {
                    near_best.push(q);
                }
            }
            if near_best.len() == 1 {
                near_best[0]
            } else {
                let mut values = Vec::with_capacity(near_best.len());
                for &q in &near_best {
                    let p = belief.predictive_with(&weights, q);
                    values.push(self.ask_value(model, belief, (known, denied), q, p, value_of)?);
                }
                let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let first = (values.iter())
                    .position(|&v| v >= top - TIE)
                    .expect("a maximum exists");
                near_best[first]
            }
        };
        let value = f64::NAN;
        self.choices
            .insert((known, denied), Choice { query, value });
        Ok(query)
    }

    /// `W(K, N)`.
    fn final_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        (known, denied): (CandidateSet, CandidateSet),
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        match Frame::of(model, known, denied).standing {
            Standing::Achievable(set) => return value_of(set),
            // Without "not sure" answers nothing is left out.
            Standing::Infeasible | Standing::LeftOut => return Ok(0.0),
            Standing::Open => {}
        }
        let q = self.choice(model, belief, known, denied, value_of)?;
        let choice = self.choices[&(known, denied)];
        if !choice.value.is_nan() {
            return Ok(choice.value);
        }
        let p = belief.predictive(q, known, denied);
        let value = self.ask_value(model, belief, (known, denied), q, p, value_of)?;
        if let Some(choice) = self.choices.get_mut(&(known, denied)) {
            choice.value = value;
        }
        Ok(value)
    }

    fn ask_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        (known, denied): (CandidateSet, CandidateSet),
        q: CandidateIndex,
        p: f64,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        let yes = self.final_value(model, belief, (known.with(q), denied), value_of)?;
        let no = self.final_value(model, belief, (known, denied.with(q)), value_of)?;
        Ok(p * yes + (1.0 - p) * no)
    }
}
