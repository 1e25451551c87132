//! The query strategy (docs/method.md): which candidate to ask about at a query
//! state `(K, N, S)` (confirmed, denied, not sure; [`knowledge`]) and the
//! expected cost of asking so.
//! Achievability of a set is a subset test against the maximal achievable
//! sets, so no product model is built here; only the values of finished
//! sets (for the tie-break) are asked of the caller.
//!
//! Every strategy runs under a belief about the person's answers, `p(q |
//! K, N)`: a learned [`Mixture`], of which an independent prior is the one
//! class. One module per strategy, each written once for every belief:
//! [`exact`] (the recursion with its tie-breaks, on the memo the belief
//! needs: [`memo`] by compatible family for one class, [`state_memo`] by
//! knowledge state for more), [`unsure`] (the recursion once "not sure" is
//! possible or said, and what a state with nothing left to ask keeps:
//! [`left_out`]), [`lookahead`] (the declared approximation) and
//! [`query_all`] (the baseline), over the inputs of [`queries`] and what
//! the maximal sets say of a query state ([`frame`]).
//! [`QuerySolver`] is the one solver; which search answers an optimal
//! strategy is its [`Tier`].

mod exact;
mod frame;
pub mod knowledge;
pub mod left_out;
mod lookahead;
mod memo;
pub mod priced;
pub mod queries;
pub mod query_all;
mod state_memo;
mod unsure;

use rustc_hash::FxHashMap;

use crate::input::StrategyKind;
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};
use exact::ExactSearch;
use frame::{Frame, Standing};
use knowledge::Knowledge;
use left_out::{kept, Kept};
use priced::{greedy, PricedSearch};
use queries::{QueryModel, StrategyTooLarge};
use query_all::in_order_cost;
use unsure::UnsureSearch;

/// What the strategy says at a knowledge state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// `K ∪ U` is achievable: done, with that set.
    Achievable(CandidateSet),
    /// `K` is not achievable: done, infeasible.
    Infeasible,
    /// Nothing is left to ask and `K ∪ S` is not achievable: done, with
    /// the kept set.
    LeftOut(Kept),
    /// Ask `candidate`; `expected_cost` is `Q(K, N, S)`.
    Ask {
        /// The candidate to ask about.
        candidate: CandidateIndex,
        /// Expected remaining cost under this strategy.
        expected_cost: f64,
        /// Where the rule would be finished, with this set: the question
        /// is asked only for its price.
        beyond: Option<CandidateSet>,
    },
}

/// How an optimal strategy is searched, from the most exact to the most
/// affordable; a session moves down a tier when a search outgrows its
/// budget, and never back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Tier {
    /// The full recursion.
    Exact,
    /// The recursion with the paper's `B0`-first reduction under uniform
    /// costs and priors: the same expected costs from a much smaller search,
    /// but ties between queries may fall differently.
    Reduced,
    /// The declared approximation of [`lookahead`].
    Lookahead,
}

/// The solver behind a session's strategy: `query_all`, or `optimal` at a
/// tier, under a belief.
///
/// With one class the belief's `θ` is the independent prior, and the solver
/// reads the model with that prior (whatever the model's own says), so a
/// session under a declared prior and one under a learned one-class prior
/// ask alike, bit for bit. The solver keeps memos for one model: pass the
/// same `model` to every call.
pub struct QuerySolver {
    kind: StrategyKind,
    tier: Tier,
    limit: usize,
    belief: Mixture,
    search: Option<ExactSearch>,
    /// The rate of "not sure" answers, `r`.
    not_sure_rate: f64,
    /// The search over `(K, N, S)`, once a state needs it.
    unsure: Option<UnsureSearch>,
    /// The price of a unit of question cost, `λ`; `None`: the rule.
    price: Option<f64>,
    /// The search for `W`, once a price is set.
    priced: Option<PricedSearch>,
    /// The model with the one class's `θ` as its prior, once seen.
    own: Option<QueryModel>,
}

impl QuerySolver {
    /// The solver of `kind` at `tier` (ignored for `query_all`) under
    /// `belief`, with a budget of `limit` memoized knowledge states.
    pub fn new(kind: StrategyKind, tier: Tier, limit: usize, belief: Mixture) -> Self {
        let search = (kind == StrategyKind::Optimal && tier != Tier::Lookahead)
            .then(|| ExactSearch::new(limit, tier == Tier::Reduced, &belief));
        QuerySolver {
            kind,
            tier,
            limit,
            belief,
            search,
            not_sure_rate: 0.0,
            unsure: None,
            price: None,
            priced: None,
            own: None,
        }
    }

    /// The solver with questions priced at `price` units of value per unit
    /// of cost; `None`: the rule. `query_all` asks as it does whatever the
    /// price.
    pub fn with_question_price(mut self, price: Option<f64>) -> Self {
        self.price = price.filter(|_| self.kind == StrategyKind::Optimal);
        self
    }

    /// The solver with "not sure" answered at `rate`, in [0, 1).
    pub fn with_not_sure_rate(mut self, rate: f64) -> Self {
        self.not_sure_rate = rate;
        self
    }

    /// Whether `knowledge` is outside the plain recursion over `(K, N)`.
    fn needs_unsure(&self, knowledge: Knowledge) -> bool {
        self.not_sure_rate > 0.0 || !knowledge.unsure.is_empty()
    }

    /// The solver of `kind` at `tier` under the model's own, independent
    /// prior.
    pub fn independent(kind: StrategyKind, tier: Tier, limit: usize, model: &QueryModel) -> Self {
        QuerySolver::new(kind, tier, limit, Mixture::independent(&model.prior))
    }

    /// The belief it asks under.
    pub fn mixture(&self) -> &Mixture {
        &self.belief
    }

    /// Whether questions have a price.
    pub fn priced(&self) -> bool {
        self.price.is_some()
    }

    /// The tier of an optimal strategy (`query_all` counts as exact).
    pub fn tier(&self) -> Tier {
        match self.kind {
            StrategyKind::QueryAll => Tier::Exact,
            StrategyKind::Optimal => self.tier,
        }
    }

    /// Memoized cost entries so far.
    pub fn memo_len(&self) -> usize {
        let plain = self.search.as_ref().map_or(0, ExactSearch::memo_len);
        let priced = self.priced.as_ref().map_or(0, PricedSearch::memo_len);
        plain + priced + self.unsure.as_ref().map_or(0, UnsureSearch::memo_len)
    }

    /// The decision at `knowledge`.
    ///
    /// `value_of(set)` gives the value of an achievable set; it is called
    /// to break ties between queries of equal cost, to choose what a state
    /// with "not sure" candidates left out keeps and, under a price, for
    /// every finished state the search meets.
    ///
    /// # Complexity
    /// Exact: O(R · |U| · |maximal|) for the `R` distinct cost keys
    /// reachable from the state, at most 3^|U| (4^|U| with "not sure"
    /// answers); under a price every state is a key. See the other
    /// strategies' modules.
    pub fn decide<E>(
        &mut self,
        model: &QueryModel,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<Decision, E>
    where
        E: From<StrategyTooLarge>,
    {
        let unsure = self.needs_unsure(knowledge);
        let model = read(&mut self.own, &self.belief, model);
        let frame = Frame::at(model, knowledge);
        let Knowledge { known, denied, .. } = knowledge;
        let (rate, limit) = (self.not_sure_rate, self.limit);
        let belief = &self.belief;
        if let Some(price) = self.price {
            let finished = match frame.standing {
                Standing::Achievable(set) => Some(set),
                _ => None,
            };
            let ask = match (&self.search, frame.standing) {
                (_, Standing::Infeasible | Standing::LeftOut) => None,
                (Some(_), _) => {
                    let search =
                        (self.priced).get_or_insert_with(|| PricedSearch::new(price, rate, limit));
                    let plan = search.plan(model, belief, knowledge, value_of)?;
                    plan.query.map(|q| (q, plan.cost))
                }
                (None, Standing::Achievable(set)) => {
                    greedy(model, belief, knowledge, set, (price, rate), value_of)?
                        .map(|(q, _)| (q, model.cost[q]))
                }
                (None, Standing::Open) => {
                    Some(lookahead::choice(model, belief, &frame, knowledge, rate))
                }
            };
            if let Some((candidate, expected_cost)) = ask {
                return Ok(Decision::Ask {
                    candidate,
                    expected_cost,
                    beyond: finished,
                });
            }
        }
        Ok(match frame.standing {
            Standing::Achievable(set) => Decision::Achievable(set),
            Standing::Infeasible => Decision::Infeasible,
            Standing::LeftOut => Decision::LeftOut(kept(model, belief, knowledge, value_of)?),
            Standing::Open => {
                let (candidate, expected_cost) = match &mut self.search {
                    Some(_) if unsure => {
                        let search =
                            (self.unsure).get_or_insert_with(|| UnsureSearch::new(rate, limit));
                        (
                            search.choice(model, belief, knowledge, value_of)?,
                            search.cost(model, belief, knowledge)?,
                        )
                    }
                    Some(search) => (
                        search.choice(model, belief, known, denied, value_of)?,
                        search.cost(model, belief, known, denied)?,
                    ),
                    None if self.kind == StrategyKind::QueryAll => (
                        frame.unknown.first().expect("an open state has unknowns"),
                        in_order_cost(model, belief, knowledge, rate, false),
                    ),
                    None => lookahead::choice(model, belief, &frame, knowledge, rate),
                };
                Decision::Ask {
                    candidate,
                    expected_cost,
                    beyond: None,
                }
            }
        })
    }

    /// The expected cost of the questions still to ask at `knowledge`
    /// under this strategy: `Q(K, N, S)`, or under a price the cost of the
    /// questions `W` asks. Only a price needs `value_of`.
    pub fn expected_cost<E>(
        &mut self,
        model: &QueryModel,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<f64, E>
    where
        E: From<StrategyTooLarge>,
    {
        if self.price.is_some() {
            return Ok(match self.decide(model, knowledge, value_of)? {
                Decision::Ask { expected_cost, .. } => expected_cost,
                _ => 0.0,
            });
        }
        let unsure = self.needs_unsure(knowledge);
        let model = read(&mut self.own, &self.belief, model);
        let (rate, limit, belief) = (self.not_sure_rate, self.limit, &self.belief);
        Ok(match &mut self.search {
            Some(_) if unsure => (self
                .unsure
                .get_or_insert_with(|| UnsureSearch::new(rate, limit)))
            .cost(model, belief, knowledge)?,
            Some(search) => search.cost(model, belief, knowledge.known, knowledge.denied)?,
            None if self.kind == StrategyKind::QueryAll => {
                in_order_cost(model, belief, knowledge, rate, false)
            }
            None => {
                let frame = Frame::at(model, knowledge);
                match frame.standing {
                    Standing::Open => lookahead::choice(model, belief, &frame, knowledge, rate).1,
                    _ => 0.0,
                }
            }
        })
    }

    /// The expected final value at `knowledge` under this strategy: the
    /// final policy's value times its honour probability (0 where
    /// infeasible), averaged over the answers. `None` where the strategy's
    /// tree from `knowledge` has more than [`MOST_WALKED`] open states, and
    /// under the priced strategy's approximation (the exact priced search
    /// knows it without a walk).
    pub fn expected_value<E>(
        &mut self,
        model: &QueryModel,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<Option<f64>, E>
    where
        E: From<StrategyTooLarge>,
    {
        match (self.price, &self.search) {
            (Some(price), Some(_)) => {
                let model = read(&mut self.own, &self.belief, model);
                let (rate, limit) = (self.not_sure_rate, self.limit);
                let search =
                    (self.priced).get_or_insert_with(|| PricedSearch::new(price, rate, limit));
                return Ok(Some(
                    search.plan(model, &self.belief, knowledge, value_of)?.value,
                ));
            }
            // Each of the approximation's steps past the rule reads the
            // value of a set per unknown candidate: a walk would cost
            // thousands of product computations.
            (Some(_), None) => return Ok(None),
            (None, _) => {}
        }
        let mut walked = FxHashMap::default();
        let mut value_of = |set| value_of(set).map_err(Walk::Value);
        let value = match self.walk(model, knowledge, &mut value_of, &mut walked) {
            Ok(value) => Ok(value),
            Err(Walk::TooLarge) => Ok(None),
            Err(Walk::Value(e)) => Err(e),
        };
        // The walk's choices are not the session's: they must not use up
        // the budget its own steps need.
        if let Some(search) = &mut self.search {
            search.forget_choices();
        }
        if let Some(search) = &mut self.unsure {
            search.forget_choices();
        }
        value
    }

    /// The expected final value by walking the strategy's decisions,
    /// memoized per state.
    fn walk<E>(
        &mut self,
        model: &QueryModel,
        knowledge: Knowledge,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, Walk<E>>,
        walked: &mut FxHashMap<Knowledge, f64>,
    ) -> Result<Option<f64>, Walk<E>> {
        if let Some(&value) = walked.get(&knowledge) {
            return Ok(Some(value));
        }
        let q = match self.decide(model, knowledge, value_of)? {
            Decision::Achievable(set) => return value_of(set).map(Some),
            Decision::Infeasible => return Ok(Some(0.0)),
            Decision::LeftOut(kept) => return Ok(Some(kept.value * kept.honour_probability)),
            Decision::Ask { candidate, .. } => candidate,
        };
        if walked.len() >= MOST_WALKED {
            return Ok(None);
        }
        let p = self.belief.predictive(q, knowledge.known, knowledge.denied);
        let mut value = 0.0;
        for (next, chance) in knowledge.branches(q, p, self.not_sure_rate) {
            match self.walk(model, next, value_of, walked)? {
                Some(then) => value += chance * then,
                None => return Ok(None),
            }
        }
        walked.insert(knowledge, value);
        Ok(Some(value))
    }
}

/// Why a walk for the expected final value stopped: its decisions outgrew
/// the strategy's budget (the value is then unknown), or a value failed.
enum Walk<E> {
    TooLarge,
    Value(E),
}

impl<E> From<StrategyTooLarge> for Walk<E> {
    fn from(_: StrategyTooLarge) -> Self {
        Walk::TooLarge
    }
}

/// A `value_of` for where no values are at hand: the rule's expected costs
/// never read one, and a search that would gets an error.
pub fn no_values(_: CandidateSet) -> Result<f64, StrategyTooLarge> {
    Err(StrategyTooLarge { limit: 0 })
}

/// The most open states a walk for the expected final value visits.
pub const MOST_WALKED: usize = 1 << 12;

/// The model the strategies read: with one class, `model` with the
/// class's `θ` as its prior (made once, in `own`).
fn read<'a>(
    own: &'a mut Option<QueryModel>,
    belief: &Mixture,
    model: &'a QueryModel,
) -> &'a QueryModel {
    if belief.classes() > 1 {
        return model;
    }
    own.get_or_insert_with(|| QueryModel {
        prior: belief.theta[0].clone(),
        ..model.clone()
    })
}
