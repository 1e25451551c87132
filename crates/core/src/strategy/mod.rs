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
pub mod queries;
pub mod query_all;
mod state_memo;
mod unsure;

use crate::input::StrategyKind;
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};
use exact::ExactSearch;
use frame::{Frame, Standing};
use knowledge::Knowledge;
use left_out::{kept, Kept};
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
            own: None,
        }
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
        plain + self.unsure.as_ref().map_or(0, UnsureSearch::memo_len)
    }

    /// The decision at `knowledge`.
    ///
    /// `value_of(set)` gives the value of an achievable set; it is called
    /// to break ties between queries of equal cost and to choose what a
    /// state with "not sure" candidates left out keeps.
    ///
    /// # Complexity
    /// Exact: O(R · |U| · |maximal|) for the `R` distinct cost keys
    /// reachable from the state, at most 3^|U| (4^|U| with "not sure"
    /// answers). See the other strategies' modules.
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
        let rate = self.not_sure_rate;
        let belief = &self.belief;
        Ok(match frame.standing {
            Standing::Achievable(set) => Decision::Achievable(set),
            Standing::Infeasible => Decision::Infeasible,
            Standing::LeftOut => Decision::LeftOut(kept(model, belief, knowledge, value_of)?),
            Standing::Open => {
                let (candidate, expected_cost) = match &mut self.search {
                    Some(_) if unsure => {
                        let limit = self.limit;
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
                }
            }
        })
    }

    /// `Q(K, N, S)` under this strategy; needs no values.
    pub fn expected_cost(
        &mut self,
        model: &QueryModel,
        knowledge: Knowledge,
    ) -> Result<f64, StrategyTooLarge> {
        let unsure = self.needs_unsure(knowledge);
        let model = read(&mut self.own, &self.belief, model);
        let (rate, limit, belief) = (self.not_sure_rate, self.limit, &self.belief);
        match &mut self.search {
            Some(_) if unsure => (self
                .unsure
                .get_or_insert_with(|| UnsureSearch::new(rate, limit)))
            .cost(model, belief, knowledge),
            Some(search) => search.cost(model, belief, knowledge.known, knowledge.denied),
            None if self.kind == StrategyKind::QueryAll => {
                Ok(in_order_cost(model, belief, knowledge, rate, false))
            }
            None => {
                let frame = Frame::at(model, knowledge);
                Ok(match frame.standing {
                    Standing::Open => lookahead::choice(model, belief, &frame, knowledge, rate).1,
                    _ => 0.0,
                })
            }
        }
    }
}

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
