//! The exact strategy: the expected-cost recursion and its tie-breaks.
//!
//! `Q(K,N) = min_q c(q) + p(q) Q(K+q, N) + (1-p(q)) Q(K, N+q)`, `Q = 0`
//! where finished. `W(K,N)` is the expected value of the final policy
//! under the chosen queries (the value of `K ∪ U` when achievable, 0 when
//! infeasible). The chosen query has the least cost; among costs within
//! [`TIE`] of it the highest `W`; among those (within [`TIE`]) the first
//! candidate. `W` is only computed where costs tie, so most finished sets
//! never need their value. Costs come from the family memo ([`super::memo`]);
//! `W` depends on `K ∪ U` itself and is memoized per `(K, N)`, only where
//! asked for.

use rustc_hash::FxHashMap;

use super::frame::{Frame, Status};
use super::memo::Memo;
use super::queries::{QueryModel, StrategyTooLarge, TIE};
use crate::sets::{CandidateIndex, CandidateSet};

/// The choice and tie-break value at one knowledge state, once asked for.
#[derive(Debug, Clone, Copy)]
struct Choice {
    /// The chosen query.
    query: CandidateIndex,
    /// `W(K, N)` (NaN until asked for).
    value: f64,
}

/// The memoized exact search, full or reduced (see [`super::Tier`]).
pub struct ExactSearch {
    memo: Memo,
    choices: FxHashMap<(CandidateSet, CandidateSet), Choice>,
    limit: usize,
    reduced: bool,
}

impl ExactSearch {
    /// A search with a budget of `limit` memoized knowledge states; with
    /// `reduced`, the `B0`-first reduction.
    pub fn new(limit: usize, reduced: bool) -> Self {
        ExactSearch {
            memo: Memo::default(),
            choices: FxHashMap::default(),
            limit,
            reduced,
        }
    }

    /// Whether this search uses the `B0`-first reduction.
    pub fn is_reduced(&self) -> bool {
        self.reduced
    }

    /// Memoized cost entries so far.
    pub fn memo_len(&self) -> usize {
        self.memo.len()
    }

    /// `Q(K, N)`.
    pub fn cost(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
    ) -> Result<f64, StrategyTooLarge> {
        let b0_first = self.reduced && model.is_uniform();
        self.memo.cost(model, known, denied, self.limit, b0_first)
    }

    /// The candidates worth asking at `(K, N)`. Given `K` only the maximal
    /// sets that contain it matter; an unknown candidate in all of them
    /// changes no status whatever the answer, so asking it only adds cost
    /// and it is left out. With the reduction and uniform costs and priors,
    /// the first unknown candidate in none of them is asked alone.
    fn options(&self, model: &QueryModel, frame: &Frame) -> CandidateSet {
        let excluded = frame.unknown.difference(frame.inside_any);
        if self.reduced && !excluded.is_empty() && model.is_uniform() {
            excluded.lowest()
        } else {
            frame.unknown.difference(frame.inside_all)
        }
    }

    fn ask_cost(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        q: CandidateIndex,
    ) -> Result<f64, StrategyTooLarge> {
        let p = model.prior[q];
        let yes = self.cost(model, known.with(q), denied)?;
        let no = self.cost(model, known, denied.with(q))?;
        Ok(model.cost[q] + p * yes + (1.0 - p) * no)
    }

    /// The query chosen at an open knowledge state.
    pub fn choice<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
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
        let best = self.cost(model, known, denied)?;
        let frame = Frame::of(model, known, denied);
        let mut options = self.options(model, &frame);
        if !self.reduced {
            // Asking a candidate in every compatible maximal set costs
            // `c(q) + Q(K, N)` (neither answer changes the canonical state),
            // so where `c(q)` is within the tie it ties with the best
            // question and competes on the final value, as in the full
            // recursion.
            let free = frame.unknown.intersection(frame.inside_all);
            options = options.union(free.intersection(model.cost_within_tie()));
        }
        let query = if options.len() == 1 {
            options.first().expect("one option")
        } else {
            // Candidates in no compatible maximal set never enter a final
            // set, so two of them with the same cost and prior have the
            // same `W`, and the first in state order wins their tie: only
            // the first of each such class needs its `W`.
            let excluded = frame.unknown.difference(frame.inside_any);
            let mut near_best: Vec<CandidateIndex> = Vec::new();
            for q in options {
                let shadowed = excluded.contains(q)
                    && near_best
                        .iter()
                        .any(|&p| excluded.contains(p) && model.interchangeable(p, q));
                if !shadowed && self.ask_cost(model, known, denied, q)? <= best + TIE {
                    near_best.push(q);
                }
            }
            if near_best.len() == 1 {
                near_best[0]
            } else {
                let mut values = Vec::with_capacity(near_best.len());
                for &q in &near_best {
                    values.push(self.ask_value(model, known, denied, q, value_of)?);
                }
                let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let first = values
                    .iter()
                    .position(|&v| v >= top - TIE)
                    .expect("a maximum exists");
                near_best[first]
            }
        };
        self.choices.insert(
            (known, denied),
            Choice {
                query,
                value: f64::NAN,
            },
        );
        Ok(query)
    }

    /// `W(K, N)`.
    fn final_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        match Frame::of(model, known, denied).status {
            Status::Achievable(set) => return value_of(set),
            Status::Infeasible => return Ok(0.0),
            Status::Open => {}
        }
        let q = self.choice(model, known, denied, value_of)?;
        let choice = self.choices[&(known, denied)];
        if !choice.value.is_nan() {
            return Ok(choice.value);
        }
        let value = self.ask_value(model, known, denied, q, value_of)?;
        if let Some(choice) = self.choices.get_mut(&(known, denied)) {
            choice.value = value;
        }
        Ok(value)
    }

    fn ask_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        q: CandidateIndex,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        let p = model.prior[q];
        let yes = self.final_value(model, known.with(q), denied, value_of)?;
        let no = self.final_value(model, known, denied.with(q), value_of)?;
        Ok(p * yes + (1.0 - p) * no)
    }
}
