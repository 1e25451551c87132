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

    /// `B0`: candidates in no maximal set.
    pub fn unachievable(&self) -> u64 {
        self.all() & !self.maximal.iter().fold(0, |covered, &m| covered | m)
    }

    /// Whether every candidate has the same cost and the same prior: then
    /// asking every unasked `B0` candidate first is optimal (the paper's
    /// theorem), and the strategy does so, in state order.
    pub fn is_uniform(&self) -> bool {
        let same = |v: &[f64]| v.windows(2).all(|w| w[0] == w[1]);
        same(&self.cost) && same(&self.prior)
    }
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    /// `Q(K, N)`.
    cost: f64,
    /// The chosen query, once asked for ([`UNSET`] before).
    choice: u32,
    /// `W(K, N)`, once asked for (NaN before).
    value: f64,
}

const UNSET: u32 = u32::MAX;

/// Memoized solver for one strategy kind.
///
/// `Q(K,N) = min_q c(q) + p(q) Q(K+q, N) + (1-p(q)) Q(K, N+q)`, `Q = 0`
/// where finished. `W(K,N)` is the expected value of the final policy
/// under the chosen queries (the value of `K ∪ U` when achievable, 0 when
/// infeasible). The chosen query has the least cost; among costs within
/// [`TIE`] of it the highest `W`; among those (within [`TIE`]) the first
/// candidate. `W` is only computed where costs tie, so most finished sets
/// never need their value.
pub struct QuerySolver {
    kind: StrategyKind,
    memo: FxHashMap<(u64, u64), Entry>,
    limit: usize,
    b0_first: bool,
}

/// Where a knowledge state stands before any search.
enum Status {
    Achievable(u64),
    Infeasible,
    Open,
}

fn status(model: &QueryModel, known: u64, denied: u64) -> Status {
    let rest = model.all() & !denied;
    if model.achievable(rest) {
        Status::Achievable(rest)
    } else if !model.achievable(known) {
        Status::Infeasible
    } else {
        Status::Open
    }
}

impl QuerySolver {
    /// A solver with a budget of `limit` memoized knowledge states.
    pub fn new(kind: StrategyKind, limit: usize) -> Self {
        QuerySolver {
            kind,
            memo: FxHashMap::default(),
            limit,
            b0_first: false,
        }
    }

    /// A solver that also asks, under uniform costs and priors, every
    /// unknown candidate outside all maximal sets compatible with `K` first
    /// (the paper's `B0`-first theorem applied to the subproblem at
    /// `(K, N)`): the same expected costs from a much smaller search, but
    /// ties between queries may fall differently than in the full recursion.
    pub fn reduced(kind: StrategyKind, limit: usize) -> Self {
        QuerySolver {
            b0_first: true,
            ..QuerySolver::new(kind, limit)
        }
    }

    /// Whether this solver uses the `B0`-first reduction.
    pub fn is_reduced(&self) -> bool {
        self.b0_first
    }

    /// The candidates worth asking at `(K, N)`: the first unknown one for
    /// `query_all`. For `optimal`, given `K` only the maximal sets that
    /// contain it matter; an unknown candidate in all of them changes no
    /// status whatever the answer, so asking it only adds cost and it is
    /// left out. With the reduction and uniform costs and priors, the first
    /// unknown candidate in none of them is asked alone.
    fn options(&self, model: &QueryModel, known: u64, denied: u64) -> u64 {
        let unknown = model.all() & !(known | denied);
        match self.kind {
            StrategyKind::QueryAll => unknown & unknown.wrapping_neg(),
            StrategyKind::Optimal => {
                let (mut inside_all, mut inside_any) = (model.all(), 0u64);
                for &m in model.maximal.iter().filter(|&&m| known & !m == 0) {
                    inside_all &= m;
                    inside_any |= m;
                }
                let excluded = unknown & !inside_any;
                if self.b0_first && excluded != 0 && model.is_uniform() {
                    excluded & excluded.wrapping_neg()
                } else {
                    unknown & !inside_all
                }
            }
        }
    }

    /// The decision at `(known, denied)`.
    ///
    /// `value_of(set)` gives the value of an achievable set; it is called
    /// only to break ties between queries of equal cost.
    ///
    /// # Complexity
    /// O(R · |U|) memo lookups for the `R` open knowledge states reachable
    /// from `(K, N)`, at most 3^|U|; each status check is O(|maximal|).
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
        Ok(match status(model, known, denied) {
            Status::Achievable(set) => Decision::Achievable(set),
            Status::Infeasible => Decision::Infeasible,
            Status::Open if self.kind == StrategyKind::QueryAll => Decision::Ask {
                candidate: (model.all() & !(known | denied)).trailing_zeros(),
                expected_cost: query_all_cost(model, known, denied),
            },
            Status::Open => Decision::Ask {
                candidate: self.choice(model, known, denied, value_of)?,
                expected_cost: self.cost(model, known, denied)?,
            },
        })
    }

    /// `Q(K, N)` under this strategy; needs no values.
    pub fn expected_cost(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
    ) -> Result<f64, StrategyTooLarge> {
        match self.kind {
            StrategyKind::QueryAll => Ok(query_all_cost(model, known, denied)),
            StrategyKind::Optimal => self.cost(model, known, denied),
        }
    }

    fn cost(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
    ) -> Result<f64, StrategyTooLarge> {
        if !matches!(status(model, known, denied), Status::Open) {
            return Ok(0.0);
        }
        if let Some(entry) = self.memo.get(&(known, denied)) {
            return Ok(entry.cost);
        }
        if self.memo.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit });
        }
        let mut best = f64::INFINITY;
        let mut rest = self.options(model, known, denied);
        while rest != 0 {
            let q = rest.trailing_zeros();
            rest &= rest - 1;
            best = best.min(self.ask_cost(model, known, denied, q)?);
        }
        self.memo.insert(
            (known, denied),
            Entry {
                cost: best,
                choice: UNSET,
                value: f64::NAN,
            },
        );
        Ok(best)
    }

    fn ask_cost(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        q: u32,
    ) -> Result<f64, StrategyTooLarge> {
        let bit = 1u64 << q;
        let p = model.prior[q as usize];
        let yes = self.cost(model, known | bit, denied)?;
        let no = self.cost(model, known, denied | bit)?;
        Ok(model.cost[q as usize] + p * yes + (1.0 - p) * no)
    }

    /// The query chosen at an open knowledge state.
    fn choice<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<u32, E> {
        let best = self.cost(model, known, denied)?;
        let entry = self.memo[&(known, denied)];
        if entry.choice != UNSET {
            return Ok(entry.choice);
        }
        let options = self.options(model, known, denied);
        let choice = if options.count_ones() == 1 {
            options.trailing_zeros()
        } else {
            let mut near_best: Vec<u32> = Vec::new();
            let mut rest = options;
            while rest != 0 {
                let q = rest.trailing_zeros();
                rest &= rest - 1;
                if self.ask_cost(model, known, denied, q)? <= best + TIE {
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
        if let Some(entry) = self.memo.get_mut(&(known, denied)) {
            entry.choice = choice;
        }
        Ok(choice)
    }

    /// `W(K, N)`.
    fn final_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<f64, E> {
        match status(model, known, denied) {
            Status::Achievable(set) => return value_of(set),
            Status::Infeasible => return Ok(0.0),
            Status::Open => {}
        }
        let q = self.choice(model, known, denied, value_of)?;
        let entry = self.memo[&(known, denied)];
        if !entry.value.is_nan() {
            return Ok(entry.value);
        }
        let value = self.ask_value(model, known, denied, q, value_of)?;
        if let Some(entry) = self.memo.get_mut(&(known, denied)) {
            entry.value = value;
        }
        Ok(value)
    }

    fn ask_value<E: From<StrategyTooLarge>>(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        q: u32,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
    ) -> Result<f64, E> {
        let bit = 1u64 << q;
        let p = model.prior[q as usize];
        let yes = self.final_value(model, known | bit, denied, value_of)?;
        let no = self.final_value(model, known, denied | bit, value_of)?;
        Ok(p * yes + (1.0 - p) * no)
    }
}

/// `Q(K, N)` of `query_all`, which asks the unknown candidates in state
/// order. What decides when it stops is only which maximal sets are still
/// compatible with the confirmed candidates, so a forward pass over (place
/// in the order, compatible family) with the probability of each family
/// gives the exact expectation without walking the decision tree.
///
/// # Complexity
/// O(|U| · F · |maximal|) for the `F` distinct compatible families that
/// arise (at most |U| + 1 per step in practice).
pub fn query_all_cost(model: &QueryModel, known: u64, denied: u64) -> f64 {
    let words = model.maximal.len().div_ceil(64).max(1);
    let contains = |family: &[u64], j: usize| family[j / 64] & (1 << (j % 64)) != 0;
    let mut compatible = vec![0u64; words];
    for (j, &m) in model.maximal.iter().enumerate() {
        if known & !m == 0 {
            compatible[j / 64] |= 1 << (j % 64);
        }
    }
    let mut alive: FxHashMap<Vec<u64>, f64> = FxHashMap::default();
    alive.insert(compatible, 1.0);
    let mut rest = model.all() & !(known | denied);
    let mut expected = 0.0;
    while rest != 0 {
        // Drop the families that are finished before asking the next one.
        alive.retain(|family, _| {
            let feasible = family.iter().any(|&w| w != 0);
            let done = (0..model.maximal.len())
                .any(|j| contains(family, j) && rest & !model.maximal[j] == 0);
            feasible && !done
        });
        if alive.is_empty() {
            break;
        }
        let q = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let p = model.prior[q];
        let mut next: FxHashMap<Vec<u64>, f64> = FxHashMap::default();
        for (family, mass) in alive {
            expected += mass * model.cost[q];
            let mut yes = family.clone();
            for (j, &m) in model.maximal.iter().enumerate() {
                if m & (1 << q) == 0 {
                    yes[j / 64] &= !(1 << (j % 64));
                }
            }
            *next.entry(yes).or_default() += p * mass;
            *next.entry(family).or_default() += (1.0 - p) * mass;
        }
        alive = next;
    }
    expected
}
