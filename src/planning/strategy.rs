//! The query strategy of SPEC 3: the exact expected-cost recursion over
//! knowledge states `(K, N)` with its tie-breaks, and the `query_all`
//! baseline. Achievability of a set is a subset test against the maximal
//! achievable sets, so no product model is built here; only the values of
//! finished sets (for the tie-break) are asked of the caller.

use rustc_hash::FxHashMap;

use super::input::StrategyKind;

/// Two expected costs (or values) closer than this are a tie.
pub const TIE: f64 = 1e-9;

/// The search grew past its budget of knowledge states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the exact query strategy needs more than {limit} knowledge states")]
pub struct StrategyTooLarge {
    /// The budget.
    pub limit: usize,
}

/// What the strategy says at a knowledge state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// `K ∪ U` is achievable: done, with that set.
    Achievable(u64),
    /// `K` is not achievable: done, infeasible.
    Infeasible,
    /// Ask candidate `candidate`; `expected_cost` is `Q(K, N)`.
    Ask {
        /// Candidate index.
        candidate: u32,
        /// Expected remaining cost under this strategy.
        expected_cost: f64,
    },
}

/// The fixed inputs of the recursion.
#[derive(Debug, Clone)]
pub struct QueryModel {
    /// Number of candidates `|H|`.
    pub num_candidates: usize,
    /// `c(q)` per candidate.
    pub cost: Vec<f64>,
    /// `p(q)` per candidate.
    pub prior: Vec<f64>,
    /// The maximal achievable sets (masks over candidates).
    pub maximal: Vec<u64>,
}

impl QueryModel {
    /// All candidates as a mask.
    pub fn all(&self) -> u64 {
        if self.num_candidates == 64 {
            u64::MAX
        } else {
            (1u64 << self.num_candidates) - 1
        }
    }

    /// Achievable iff contained in a maximal achievable set. O(|maximal|).
    pub fn achievable(&self, set: u64) -> bool {
        self.maximal.iter().any(|&m| set & !m == 0)
    }
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    cost: f64,
    value: f64,
    choice: u32,
}

const FINISHED: u32 = u32::MAX;

/// Memoized solver for one strategy kind.
///
/// `Q(K,N) = min_q c(q) + p(q) Q(K+q, N) + (1-p(q)) Q(K, N+q)`, `Q = 0`
/// where finished. Alongside, `W(K,N)` is the expected value of the final
/// policy (the value of `K ∪ U` when achievable, 0 when infeasible). The
/// chosen query has the least cost; among costs within [`TIE`] of it the
/// highest `W`; among those (within [`TIE`]) the first candidate.
pub struct QuerySolver {
    kind: StrategyKind,
    memo: FxHashMap<(u64, u64), Entry>,
    limit: usize,
}

impl QuerySolver {
    /// A solver with a budget of `limit` memoized knowledge states.
    pub fn new(kind: StrategyKind, limit: usize) -> Self {
        QuerySolver {
            kind,
            memo: FxHashMap::default(),
            limit,
        }
    }

    /// The decision at `(known, denied)`.
    ///
    /// `value_of(set)` gives the value of an achievable set; it is called
    /// once per distinct finished set reached.
    ///
    /// # Complexity
    /// O(R · |U|) memo lookups for the `R` non-finished knowledge states
    /// reachable from `(K, N)`, at most 3^|U|; each finished check is
    /// O(|maximal|).
    pub fn decide<E>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<Decision, E>
    where
        E: From<StrategyTooLarge>,
    {
        let entry = self.solve(model, known, denied, value_of)?;
        Ok(if entry.choice != FINISHED {
            Decision::Ask {
                candidate: entry.choice,
                expected_cost: entry.cost,
            }
        } else if model.achievable(known | (model.all() & !(known | denied))) {
            Decision::Achievable(known | (model.all() & !(known | denied)))
        } else {
            Decision::Infeasible
        })
    }

    /// `Q(K, N)` under this strategy.
    pub fn expected_cost<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<f64, E> {
        Ok(self.solve(model, known, denied, value_of)?.cost)
    }

    fn solve<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<Entry, E> {
        let unknown = model.all() & !(known | denied);
        if model.achievable(known | unknown) {
            return Ok(Entry {
                cost: 0.0,
                value: value_of(known | unknown)?,
                choice: FINISHED,
            });
        }
        if !model.achievable(known) {
            return Ok(Entry {
                cost: 0.0,
                value: 0.0,
                choice: FINISHED,
            });
        }
        if let Some(&entry) = self.memo.get(&(known, denied)) {
            return Ok(entry);
        }
        if self.memo.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let entry = match self.kind {
            StrategyKind::QueryAll => {
                let q = unknown.trailing_zeros();
                let (cost, value) = self.ask(model, known, denied, q, value_of)?;
                Entry {
                    cost,
                    value,
                    choice: q,
                }
            }
            StrategyKind::Optimal => {
                let mut options: [(f64, f64); 64] = [(0.0, 0.0); 64];
                let mut best_cost = f64::INFINITY;
                let mut rest = unknown;
                while rest != 0 {
                    let q = rest.trailing_zeros();
                    rest &= rest - 1;
                    options[q as usize] = self.ask(model, known, denied, q, value_of)?;
                    best_cost = best_cost.min(options[q as usize].0);
                }
                let near_best = |q: u32| options[q as usize].0 <= best_cost + TIE;
                let mut best_value = f64::NEG_INFINITY;
                let mut rest = unknown;
                while rest != 0 {
                    let q = rest.trailing_zeros();
                    rest &= rest - 1;
                    if near_best(q) {
                        best_value = best_value.max(options[q as usize].1);
                    }
                }
                let mut rest = unknown;
                let mut choice = FINISHED;
                while rest != 0 {
                    let q = rest.trailing_zeros();
                    rest &= rest - 1;
                    if near_best(q) && options[q as usize].1 >= best_value - TIE {
                        choice = q;
                        break;
                    }
                }
                Entry {
                    cost: options[choice as usize].0,
                    value: options[choice as usize].1,
                    choice,
                }
            }
        };
        self.memo.insert((known, denied), entry);
        Ok(entry)
    }

    /// Cost and final value of asking `q` now.
    fn ask<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        q: u32,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<(f64, f64), E> {
        let bit = 1u64 << q;
        let p = model.prior[q as usize];
        let yes = self.solve(model, known | bit, denied, value_of)?;
        let no = self.solve(model, known, denied | bit, value_of)?;
        Ok((
            model.cost[q as usize] + p * yes.cost + (1.0 - p) * no.cost,
            p * yes.value + (1.0 - p) * no.value,
        ))
    }
}
