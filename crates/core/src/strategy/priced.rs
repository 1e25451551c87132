//! The strategy with a price on questions: at each query state `k`, stop
//! or ask, whichever has the higher expected utility
//!
//! `W(k) = max(stop(k), max_q −λ·c(q) + Σ_answers chance · W(next))`,
//!
//! `λ` the price of one unit of question cost in units of value. `stop(k)`
//! is the value of the policy the rule would end with at `k` times its
//! honour probability where the rule is finished (0 where infeasible), and
//! `−∞` where the rule still has to ask; so the priced strategy asks at
//! least what the rule asks, and more where a "no" would buy a better
//! policy. Ties within [`TIE`] go to stopping, then to the higher expected
//! final value, then to the first candidate. `W` is at most 1 but may be
//! far below 0 at a high price, so two utilities tie within [`TIE`] times
//! the larger magnitude where that is above 1: rounding the sum of prices
//! that large takes more than [`TIE`], and would decide the tie by the
//! order of the additions.
//!
//! Unlike the rule's search, `W` reads the value of every finished state
//! it meets, so the search also counts the values it asks for: past
//! [`MOST_VALUES`] distinct sets it is too large, as past its budget of
//! states.

use rustc_hash::FxHashMap;

use super::frame::{Frame, Standing};
use super::knowledge::Knowledge;
use super::left_out::kept;
use super::queries::{QueryModel, StrategyTooLarge, TIE};
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};

/// The most distinct sets whose values one priced search reads: each may
/// be a product computation of milliseconds.
pub const MOST_VALUES: usize = 1 << 10;

/// The most knowledge states one priced search holds.
pub const MOST_STATES: usize = 1 << 21;

/// The most open candidates the exact priced search takes on: it has no
/// family memo, so it visits up to 3^|U| states.
pub const MOST_CANDIDATES: usize = 16;

/// What the priced strategy does at a state, and what it expects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Plan {
    /// `W(k)`.
    pub(super) utility: f64,
    /// The expected final value (the final policy's value times its honour
    /// probability; 0 where infeasible).
    pub(super) value: f64,
    /// The expected cost of the questions still to ask.
    pub(super) cost: f64,
    /// The question to ask; `None`: stop.
    pub(super) query: Option<CandidateIndex>,
}

impl Plan {
    fn stop(value: f64) -> Plan {
        Plan {
            utility: value,
            value,
            cost: 0.0,
            query: None,
        }
    }
}

/// The memoized search for `W` over `(K, N, S)`.
pub(super) struct PricedSearch {
    price: f64,
    rate: f64,
    limit: usize,
    plans: FxHashMap<Knowledge, Plan>,
    values: FxHashMap<CandidateSet, f64>,
}

impl PricedSearch {
    /// A search at `price` with "not sure" at `rate`, within `limit` states.
    pub(super) fn new(price: f64, rate: f64, limit: usize) -> Self {
        PricedSearch {
            price,
            rate,
            limit: limit.min(MOST_STATES),
            plans: FxHashMap::default(),
            values: FxHashMap::default(),
        }
    }

    pub(super) fn memo_len(&self) -> usize {
        self.plans.len()
    }

    /// The plan at `knowledge`.
    ///
    /// # Complexity
    /// O(|U|) per state for every `(K, N, S)` reachable from it (at most
    /// 3^|U|, 4^|U| with "not sure" answers), plus one value per distinct
    /// finished set.
    pub(super) fn plan<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        belief: &Mixture,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<Plan, E> {
        if let Some(&plan) = self.plans.get(&knowledge) {
            return Ok(plan);
        }
        let frame = Frame::at(model, knowledge);
        let stop = match frame.standing {
            Standing::Infeasible => return Ok(Plan::stop(0.0)),
            Standing::LeftOut => {
                let mut value_of = |set| self.value(set, value_of);
                let kept = kept(model, belief, knowledge, &mut value_of)?;
                return Ok(Plan::stop(kept.value * kept.honour_probability));
            }
            Standing::Achievable(set) => Some(self.value(set, value_of)?),
            Standing::Open => None,
        };
        if self.plans.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let weights = belief.class_weights(knowledge.known, knowledge.denied);
        let mut asks: Vec<Plan> = Vec::new();
        for q in frame.unknown {
            let price = self.price * model.cost[q];
            // No final value is above 1, so a question dearer than what
            // stopping misses of 1 can neither win nor tie.
            if stop.is_some_and(|stop| 1.0 - price < stop - TIE) {
                continue;
            }
            let p = belief.predictive_with(&weights, q);
            let mut ask = Plan {
                utility: -price,
                value: 0.0,
                cost: model.cost[q],
                query: Some(q),
            };
            for (next, chance) in knowledge.branches(q, p, self.rate) {
                let then = self.plan(model, belief, next, value_of)?;
                ask.utility += chance * then.utility;
                ask.value += chance * then.value;
                ask.cost += chance * then.cost;
            }
            asks.push(ask);
        }
        let best = asks
            .iter()
            .map(|a| a.utility)
            .fold(f64::NEG_INFINITY, f64::max);
        let near = best - TIE * best.abs().max(1.0);
        let plan = match stop {
            Some(stop) if stop >= near => Plan::stop(stop),
            _ => {
                asks.retain(|a| a.utility >= near);
                let top = asks
                    .iter()
                    .map(|a| a.value)
                    .fold(f64::NEG_INFINITY, f64::max);
                *(asks.iter())
                    .find(|a| a.value >= top - TIE)
                    .expect("an open state has a question")
            }
        };
        self.plans.insert(knowledge, plan);
        Ok(plan)
    }

    /// The value of `set`, read once per search.
    fn value<E: From<StrategyTooLarge>>(
        &mut self,
        set: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E> {
        if let Some(&value) = self.values.get(&set) {
            return Ok(value);
        }
        if self.values.len() >= MOST_VALUES {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let value = value_of(set)?;
        self.values.insert(set, value);
        Ok(value)
    }
}

/// The declared approximation past the exact budgets, at a state where
/// the rule is finished with `set`: the question with the best
/// `p_no · (V(set \ q) − V(set)) − λ·c(q)` while that is positive (ties to
/// the first), `p_no` the chance of a "no" (`(1 − r)·(1 − p)`), with that
/// gain; `None`: stop.
pub(super) fn greedy<E>(
    model: &QueryModel,
    belief: &Mixture,
    knowledge: Knowledge,
    set: CandidateSet,
    (price, rate): (f64, f64),
    value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
) -> Result<Option<(CandidateIndex, f64)>, E> {
    let weights = belief.class_weights(knowledge.known, knowledge.denied);
    let unknown = knowledge.unknown(model.all());
    let value = value_of(set)?;
    let mut best: Option<(CandidateIndex, f64)> = None;
    for q in unknown {
        let p_no = (1.0 - rate) * (1.0 - belief.predictive_with(&weights, q));
        let gain = p_no * (value_of(set.without(q))? - value) - price * model.cost[q];
        if gain > TIE && best.is_none_or(|(_, g)| gain > g + TIE) {
            best = Some((q, gain));
        }
    }
    Ok(best)
}
