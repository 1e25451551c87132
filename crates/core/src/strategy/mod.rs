//! The query strategy (docs/method.md): which candidate to ask about at a knowledge
//! state `(K, N)` (confirmed, denied) and the expected cost of asking so.
//! Achievability of a set is a subset test against the maximal achievable
//! sets, so no product model is built here; only the values of finished
//! sets (for the tie-break) are asked of the caller.
//!
//! One module per solver: [`exact`] (the recursion with its tie-breaks, on
//! the family memo of [`memo`]), [`lookahead`] (the declared approximation)
//! and [`query_all`] (the baseline), over the inputs of [`queries`] and
//! what the maximal sets say of a knowledge state ([`frame`]).
//! [`QuerySolver`] is one of them; which one answers an optimal strategy is
//! its [`Tier`]. [`MixtureSolver`] runs the same strategies with `p(q)` the
//! posterior predictive of a learned [`Mixture`] (`conditional`).

mod conditional;
mod exact;
mod frame;
mod lookahead;
mod memo;
pub mod queries;
pub mod query_all;

use crate::input::StrategyKind;
use crate::learning::Mixture;
use crate::sets::{CandidateIndex, CandidateSet};
use conditional::ConditionalSearch;
use exact::ExactSearch;
use frame::{Frame, Status};
use queries::{QueryModel, StrategyTooLarge};
use query_all::query_all_cost;

/// What the strategy says at a knowledge state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// `K ∪ U` is achievable: done, with that set.
    Achievable(CandidateSet),
    /// `K` is not achievable: done, infeasible.
    Infeasible,
    /// Ask `candidate`; `expected_cost` is `Q(K, N)`.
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

/// The solver behind a session's strategy.
pub enum QuerySolver {
    /// `query_all`: the unknown candidates in state order.
    QueryAll,
    /// `optimal` by exact search, full or reduced.
    Exact(ExactSearch),
    /// `optimal` approximated by one step of lookahead on `query_all`.
    Lookahead,
}

impl QuerySolver {
    /// The solver of `kind` at `tier` (ignored for `query_all`), with a
    /// budget of `limit` memoized knowledge states.
    pub fn new(kind: StrategyKind, tier: Tier, limit: usize) -> Self {
        match (kind, tier) {
            (StrategyKind::QueryAll, _) => QuerySolver::QueryAll,
            (StrategyKind::Optimal, Tier::Exact) => {
                QuerySolver::Exact(ExactSearch::new(limit, false))
            }
            (StrategyKind::Optimal, Tier::Reduced) => {
                QuerySolver::Exact(ExactSearch::new(limit, true))
            }
            (StrategyKind::Optimal, Tier::Lookahead) => QuerySolver::Lookahead,
        }
    }

    /// The tier of an optimal strategy (`query_all` counts as exact).
    pub fn tier(&self) -> Tier {
        match self {
            QuerySolver::QueryAll => Tier::Exact,
            QuerySolver::Exact(search) if search.is_reduced() => Tier::Reduced,
            QuerySolver::Exact(_) => Tier::Exact,
            QuerySolver::Lookahead => Tier::Lookahead,
        }
    }

    /// Memoized cost entries so far.
    pub fn memo_len(&self) -> usize {
        match self {
            QuerySolver::Exact(search) => search.memo_len(),
            QuerySolver::QueryAll | QuerySolver::Lookahead => 0,
        }
    }

    /// The decision at `(known, denied)`.
    ///
    /// `value_of(set)` gives the value of an achievable set; it is called
    /// only to break ties between queries of equal cost.
    ///
    /// # Complexity
    /// Exact: O(R · |U| · |maximal|) for the `R` distinct cost keys
    /// reachable from `(K, N)`, at most 3^|U|. See the other solvers' modules.
    pub fn decide<E>(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<Decision, E>
    where
        E: From<StrategyTooLarge>,
    {
        let frame = Frame::of(model, known, denied);
        Ok(match frame.status {
            Status::Achievable(set) => Decision::Achievable(set),
            Status::Infeasible => Decision::Infeasible,
            Status::Open => {
                let (candidate, expected_cost) = match self {
                    QuerySolver::QueryAll => (
                        frame.unknown.first().expect("an open state has unknowns"),
                        query_all_cost(model, known, denied),
                    ),
                    QuerySolver::Lookahead => lookahead::choice(model, &frame, known, denied),
                    QuerySolver::Exact(search) => (
                        search.choice(model, known, denied, value_of)?,
                        search.cost(model, known, denied)?,
                    ),
                };
                Decision::Ask {
                    candidate,
                    expected_cost,
                }
            }
        })
    }

    /// `Q(K, N)` under this strategy; needs no values.
    pub fn expected_cost(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
    ) -> Result<f64, StrategyTooLarge> {
        match self {
            QuerySolver::QueryAll => Ok(query_all_cost(model, known, denied)),
            QuerySolver::Lookahead => {
                let frame = Frame::of(model, known, denied);
                Ok(match frame.status {
                    Status::Open => lookahead::choice(model, &frame, known, denied).1,
                    _ => 0.0,
                })
            }
            QuerySolver::Exact(search) => search.cost(model, known, denied),
        }
    }
}

/// The strategy of [`QuerySolver`] with `p(q)` replaced by the posterior
/// predictive `p(q | K, N)` of a mixture.
///
/// With one class the predictive is `θ[0][q]` whatever the answers, so this
/// is [`QuerySolver`] itself on the model with that prior: the same
/// questions and the same expected costs, bit for bit. With more, every
/// solver reads the conditional probabilities (`conditional`): the exact
/// and reduced tiers run the full search, since the reduced search's
/// `B0`-first reduction needs independent, equal priors, and `query_all`
/// and the lookahead take their expectations under the mixture.
///
/// The solver keeps memos for one model: pass the same `model` (whose
/// `prior` it ignores) to every call.
pub struct MixtureSolver {
    mixture: Mixture,
    inner: Conditional,
}

enum Conditional {
    /// One class: today's solver, and the model with its prior once seen.
    Independent(QuerySolver, Option<QueryModel>),
    /// `query_all` under the mixture.
    QueryAll,
    /// The full search under the mixture, at tier `Exact` or `Reduced`.
    Exact(ConditionalSearch, Tier),
    /// The lookahead under the mixture.
    Lookahead,
}

impl MixtureSolver {
    /// The solver of `kind` at `tier` under `mixture`, with a budget of
    /// `limit` memoized knowledge states.
    pub fn new(kind: StrategyKind, tier: Tier, limit: usize, mixture: Mixture) -> Self {
        let inner = if mixture.classes() == 1 {
            Conditional::Independent(QuerySolver::new(kind, tier, limit), None)
        } else {
            match (kind, tier) {
                (StrategyKind::QueryAll, _) => Conditional::QueryAll,
                (StrategyKind::Optimal, Tier::Lookahead) => Conditional::Lookahead,
                (StrategyKind::Optimal, tier) => {
                    Conditional::Exact(ConditionalSearch::new(limit), tier)
                }
            }
        };
        MixtureSolver { mixture, inner }
    }

    /// The mixture.
    pub fn mixture(&self) -> &Mixture {
        &self.mixture
    }

    /// The tier of an optimal strategy (`query_all` counts as exact).
    pub fn tier(&self) -> Tier {
        match &self.inner {
            Conditional::Independent(solver, _) => solver.tier(),
            Conditional::QueryAll => Tier::Exact,
            Conditional::Exact(_, tier) => *tier,
            Conditional::Lookahead => Tier::Lookahead,
        }
    }

    /// Memoized cost entries so far.
    pub fn memo_len(&self) -> usize {
        match &self.inner {
            Conditional::Independent(solver, _) => solver.memo_len(),
            Conditional::Exact(search, _) => search.memo_len(),
            Conditional::QueryAll | Conditional::Lookahead => 0,
        }
    }

    /// The decision at `(known, denied)`, as [`QuerySolver::decide`].
    pub fn decide<E>(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
        value_of: &mut dyn FnMut(CandidateSet) -> Result<f64, E>,
    ) -> Result<Decision, E>
    where
        E: From<StrategyTooLarge>,
    {
        let mixture = &self.mixture;
        if let Conditional::Independent(solver, own) = &mut self.inner {
            let own = own.get_or_insert_with(|| with_prior(model, mixture));
            return solver.decide(own, known, denied, value_of);
        }
        let frame = Frame::of(model, known, denied);
        Ok(match frame.status {
            Status::Achievable(set) => Decision::Achievable(set),
            Status::Infeasible => Decision::Infeasible,
            Status::Open => {
                let (candidate, expected_cost) = match &mut self.inner {
                    Conditional::Independent(..) => unreachable!("answered above"),
                    Conditional::QueryAll => (
                        frame.unknown.first().expect("an open state has unknowns"),
                        conditional::in_order_cost(model, mixture, known, denied, false),
                    ),
                    Conditional::Lookahead => {
                        conditional::lookahead_choice(model, mixture, &frame, known, denied)
                    }
                    Conditional::Exact(search, _) => (
                        search.choice(model, mixture, known, denied, value_of)?,
                        search.cost(model, mixture, known, denied)?,
                    ),
                };
                Decision::Ask {
                    candidate,
                    expected_cost,
                }
            }
        })
    }

    /// `Q(K, N)` under this strategy and the mixture; needs no values.
    pub fn expected_cost(
        &mut self,
        model: &QueryModel,
        known: CandidateSet,
        denied: CandidateSet,
    ) -> Result<f64, StrategyTooLarge> {
        let mixture = &self.mixture;
        match &mut self.inner {
            Conditional::Independent(solver, own) => {
                let own = own.get_or_insert_with(|| with_prior(model, mixture));
                solver.expected_cost(own, known, denied)
            }
            Conditional::QueryAll => Ok(conditional::in_order_cost(
                model, mixture, known, denied, false,
            )),
            Conditional::Lookahead => {
                let frame = Frame::of(model, known, denied);
                Ok(match frame.status {
                    Status::Open => {
                        conditional::lookahead_choice(model, mixture, &frame, known, denied).1
                    }
                    _ => 0.0,
                })
            }
            Conditional::Exact(search, _) => search.cost(model, mixture, known, denied),
        }
    }
}

/// `model` with `p(q)` the one class's `θ`.
fn with_prior(model: &QueryModel, mixture: &Mixture) -> QueryModel {
    QueryModel {
        prior: mixture.theta[0].clone(),
        ..model.clone()
    }
}
