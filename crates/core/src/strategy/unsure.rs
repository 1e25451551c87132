//! The exact strategy once a person may answer "not sure": the recursion
//! over query states `(K, N, S)`,
//!
//! `Q(K,N,S) = min_q c(q) + (1−r)·[p·Q(K+q,N,S) + (1−p)·Q(K,N+q,S)] + r·Q(K,N,S+q)`,
//!
//! `r` the rate of "not sure" answers, `Q = 0` where finished (achievable,
//! infeasible, or nothing left to ask), with the tie-breaks of the plain
//! recursion ([`super::exact`]): the higher expected final value, then the
//! first candidate. The final value of a state where some "not sure"
//! candidates are left out is its kept set's value times its honour
//! probability ([`super::left_out`]).
//!
//! None of the plain recursion's shortcuts is taken: with "not sure"
//! answers a state is done only once nothing is left to ask, so a candidate
//! in every compatible maximal set is a question too, and `Q` reads `S`.
//! Costs and choices are memoized per state; `p` is the belief's predictive
//! at `(K, N)`, since learning ignores "not sure" answers.

use rustc_hash::FxHashMap;

use super::frame::{Frame, Standing};
use super::knowledge::Knowledge;
use super::left_out::kept;
use super::queries::{QueryModel, StrategyTooLarge, TIE};
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};

/// The memoized search over `(K, N, S)`.
pub(super) struct UnsureSearch {
    rate: f64,
    limit: usize,
    costs: FxHashMap<Knowledge, f64>,
    /// The chosen query, and `W` once asked for.
    choices: FxHashMap<Knowledge, (CandidateIndex, Option<f64>)>,
}

impl UnsureSearch {
    /// A search with "not sure" at `rate` and a budget of `limit` states.
    pub(super) fn new(rate: f64, limit: usize) -> Self {
        UnsureSearch {
            rate,
            limit,
            costs: FxHashMap::default(),
            choices: FxHashMap::default(),
        }
    }

    /// Forgets the chosen queries (the costs stay).
    pub(super) fn forget_choices(&mut self) {
        self.choices.clear();
    }

    pub(super) fn memo_len(&self) -> usize {
        self.costs.len()
    }

    /// `Q(K, N, S)`.
    pub(super) fn cost(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        knowledge: Knowledge,
    ) -> Result<f64, StrategyTooLarge> {
        let frame = Frame::at(model, knowledge);
        if !matches!(frame.standing, Standing::Open) {
            return Ok(0.0);
        }
        if let Some(&cost) = self.costs.get(&knowledge) {
            return Ok(cost);
        }
        if self.costs.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit });
        }
        let weights = belief.class_weights(knowledge.known, knowledge.denied);
        let mut best = f64::INFINITY;
        for q in frame.unknown {
            let p = belief.predictive_with(&weights, q);
            best = best.min(self.ask_cost(model, belief, knowledge, q, p)?);
        }
        self.costs.insert(knowledge, best);
        Ok(best)
    }

    fn ask_cost(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        knowledge: Knowledge,
        q: CandidateIndex,
        p: f64,
    ) -> Result<f64, StrategyTooLarge> {
        let mut expected = 0.0;
        for (next, weight) in knowledge.branches(q, p, self.rate) {
            expected += weight * self.cost(model, belief, next)?;
        }
        Ok(model.cost[q] + expected)
    }

    /// The query chosen at an open state.
    pub(super) fn choice<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<CandidateIndex, E> {
        if let Some(&(query, _)) = self.choices.get(&knowledge) {
            return Ok(query);
        }
        if self.choices.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let best = self.cost(model, belief, knowledge)?;
        let frame = Frame::at(model, knowledge);
        let weights = belief.class_weights(knowledge.known, knowledge.denied);
        let mut near_best = Vec::new();
        for q in frame.unknown {
            let p = belief.predictive_with(&weights, q);
            if self.ask_cost(model, belief, knowledge, q, p)? <= best + TIE {
                near_best.push((q, p));
            }
        }
        let query = if near_best.len() == 1 {
            near_best[0].0
        } else {
            let mut values = Vec::with_capacity(near_best.len());
            for &(q, p) in &near_best {
                values.push(self.ask_value(model, belief, knowledge, q, p, value_of)?);
            }
            let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let first = (values.iter())
                .position(|&v| v >= top - TIE)
                .expect("a maximum exists");
            near_best[first].0
        };
        self.choices.insert(knowledge, (query, None));
        Ok(query)
    }

    /// `W(K, N, S)`: the expected final value under the chosen queries.
    fn final_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        match Frame::at(model, knowledge).standing {
            Standing::Achievable(set) => return value_of(set),
            Standing::Infeasible => return Ok(0.0),
            Standing::LeftOut => {
                let kept = kept(model, belief, knowledge, value_of)?;
                return Ok(kept.value * kept.honour_probability);
            }
            Standing::Open => {}
        }
        let q = self.choice(model, belief, knowledge, value_of)?;
        if let Some(value) = self.choices[&knowledge].1 {
            return Ok(value);
        }
        let p = belief.predictive(q, knowledge.known, knowledge.denied);
        let value = self.ask_value(model, belief, knowledge, q, p, value_of)?;
        self.choices.insert(knowledge, (q, Some(value)));
        Ok(value)
    }

    fn ask_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        knowledge: Knowledge,
        q: CandidateIndex,
        p: f64,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        let mut expected = 0.0;
        for (next, weight) in knowledge.branches(q, p, self.rate) {
            expected += weight * self.final_value(model, belief, next, value_of)?;
        }
        Ok(expected)
    }
}
