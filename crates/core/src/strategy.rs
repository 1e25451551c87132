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

    /// The candidates whose cost is within [`TIE`] of nothing.
    pub fn cost_within_tie(&self) -> u64 {
        (0..self.num_candidates)
            .filter(|&i| self.cost[i] <= TIE)
            .fold(0, |mask, i| mask | (1u64 << i))
    }

    /// Whether every candidate has the same cost and the same prior: then
    /// asking every unasked `B0` candidate first is optimal (the paper's
    /// theorem), and the strategy does so, in state order.
    pub fn is_uniform(&self) -> bool {
        let same = |v: &[f64]| v.windows(2).all(|w| w[0] == w[1]);
        same(&self.cost) && same(&self.prior)
    }
}

/// The choice and tie-break value at one knowledge state, once asked for.
#[derive(Debug, Clone, Copy)]
struct Choice {
    /// The chosen query.
    query: u32,
    /// `W(K, N)` (NaN until asked for).
    value: f64,
}

/// Memoized solver for one strategy kind.
///
/// `Q(K,N) = min_q c(q) + p(q) Q(K+q, N) + (1-p(q)) Q(K, N+q)`, `Q = 0`
/// where finished. `W(K,N)` is the expected value of the final policy
/// under the chosen queries (the value of `K ∪ U` when achievable, 0 when
/// infeasible). The chosen query has the least cost; among costs within
/// [`TIE`] of it the highest `W`; among those (within [`TIE`]) the first
/// candidate. `W` is only computed where costs tie, so most finished sets
/// never need their value.
///
/// `Q` depends on `(K, N)` only through the family `F` of maximal sets that
/// contain `K` and the unknown candidates outside `∩F` (those inside `∩F`
/// never change a status, see [`QuerySolver::options`]); `F` is named by
/// `∩F`. Costs are memoized under that key, so knowledge states that
/// differ only in what no longer matters share one entry. `W` depends on
/// `K ∪ U` itself and is memoized per `(K, N)`, only where asked for.
pub struct QuerySolver {
    kind: StrategyKind,
    memo: Memo,
    choices: FxHashMap<(u64, u64), Choice>,
    limit: usize,
    b0_first: bool,
    lookahead: bool,
}

/// Where a knowledge state stands before any search.
enum Status {
    Achievable(u64),
    Infeasible,
    Open,
}

/// What the maximal sets say about a knowledge state, from one pass.
struct Frame {
    status: Status,
    /// `∩F`: candidates in every maximal set compatible with `K`.
    inside_all: u64,
    /// `∪F`.
    inside_any: u64,
    /// `U`.
    unknown: u64,
}

impl Frame {
    fn of(model: &QueryModel, known: u64, denied: u64) -> Frame {
        let all = model.all();
        let rest = all & !denied;
        let (mut inside_all, mut inside_any, mut compatible) = (all, 0u64, false);
        let mut done = false;
        for &m in model.maximal.iter().filter(|&&m| known & !m == 0) {
            compatible = true;
            inside_all &= m;
            inside_any |= m;
            done |= rest & !m == 0;
        }
        let status = if done {
            Status::Achievable(rest)
        } else if !compatible {
            Status::Infeasible
        } else {
            Status::Open
        };
        Frame {
            status,
            inside_all,
            inside_any,
            unknown: all & !(known | denied),
        }
    }

    /// The memo key of the cost (see [`QuerySolver`]).
    fn key(&self) -> (u64, u64) {
        (self.inside_all, self.unknown & !self.inside_all)
    }
}

impl QuerySolver {
    /// A solver with a budget of `limit` memoized knowledge states.
    pub fn new(kind: StrategyKind, limit: usize) -> Self {
        QuerySolver {
            kind,
            memo: Memo::Unset,
            choices: FxHashMap::default(),
            limit,
            b0_first: false,
            lookahead: false,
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

    /// The declared approximation for where exact search is out of reach:
    /// at each knowledge state it asks the question that would be best if
    /// every later one followed `query_all`'s order, skipping questions
    /// that can change nothing (one step of policy improvement on that
    /// baseline). Its reported expected cost is that one-step estimate, an
    /// upper bound on its true expected cost and never above `query_all`'s;
    /// each decision costs O(|U|² · F · |maximal|) and needs no memo.
    pub fn lookahead() -> Self {
        QuerySolver {
            lookahead: true,
            ..QuerySolver::new(StrategyKind::Optimal, 0)
        }
    }

    /// Whether this is the approximate [`QuerySolver::lookahead`].
    pub fn is_lookahead(&self) -> bool {
        self.lookahead
    }

    /// The lookahead's question at an open knowledge state and its
    /// estimate of the expected remaining cost; ties go to the first.
    fn lookahead_choice(&self, model: &QueryModel, known: u64, denied: u64) -> (u32, f64) {
        let frame = Frame::of(model, known, denied);
        let mut best = (u32::MAX, f64::INFINITY);
        let mut rest = frame.unknown & !frame.inside_all;
        while rest != 0 {
            let q = rest.trailing_zeros();
            rest &= rest - 1;
            let bit = 1u64 << q;
            let p = model.prior[q as usize];
            let estimate = model.cost[q as usize]
                + p * in_order_cost(model, known | bit, denied, true)
                + (1.0 - p) * in_order_cost(model, known, denied | bit, true);
            if estimate < best.1 - TIE {
                best = (q, estimate);
            }
        }
        best
    }

    /// Memoized cost entries so far.
    pub fn memo_len(&self) -> usize {
        match &self.memo {
            Memo::Unset => 0,
            Memo::Narrow(memo) => memo.costs.len(),
            Memo::Medium(memo) => memo.costs.len(),
            Memo::Wide(costs) => costs.len(),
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
    fn options(&self, model: &QueryModel, frame: &Frame) -> u64 {
        let unknown = frame.unknown;
        match self.kind {
            StrategyKind::QueryAll => unknown & unknown.wrapping_neg(),
            StrategyKind::Optimal => {
                let excluded = unknown & !frame.inside_any;
                if self.b0_first && excluded != 0 && model.is_uniform() {
                    excluded & excluded.wrapping_neg()
                } else {
                    unknown & !frame.inside_all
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
    /// O(R · |U| · |maximal|) for the `R` distinct cost keys reachable from
    /// `(K, N)`, at most 3^|U|.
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
        let frame = Frame::of(model, known, denied);
        Ok(match frame.status {
            Status::Achievable(set) => Decision::Achievable(set),
            Status::Infeasible => Decision::Infeasible,
            Status::Open if self.kind == StrategyKind::QueryAll => Decision::Ask {
                candidate: frame.unknown.trailing_zeros(),
                expected_cost: query_all_cost(model, known, denied),
            },
            Status::Open if self.lookahead => {
                let (candidate, expected_cost) = self.lookahead_choice(model, known, denied);
                Decision::Ask {
                    candidate,
                    expected_cost,
                }
            }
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
            StrategyKind::Optimal if self.lookahead => {
                Ok(match Frame::of(model, known, denied).status {
                    Status::Open => self.lookahead_choice(model, known, denied).1,
                    _ => 0.0,
                })
            }
            StrategyKind::Optimal => self.cost(model, known, denied),
        }
    }

    fn cost(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
    ) -> Result<f64, StrategyTooLarge> {
        if matches!(self.memo, Memo::Unset) {
            self.memo = Memo::for_model(model);
        }
        let b0_first = self.b0_first && model.is_uniform();
        match &mut self.memo {
            Memo::Narrow(memo) => return memo.cost(model, known, denied, self.limit, b0_first),
            Memo::Medium(memo) => return memo.cost(model, known, denied, self.limit, b0_first),
            Memo::Unset | Memo::Wide(_) => {}
        }
        let frame = Frame::of(model, known, denied);
        if !matches!(frame.status, Status::Open) {
            return Ok(0.0);
        }
        let key = frame.key();
        let Memo::Wide(costs) = &self.memo else {
            unreachable!("set above")
        };
        if let Some(&cost) = costs.get(&key) {
            return Ok(cost);
        }
        if costs.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit });
        }
        let mut best = f64::INFINITY;
        let mut rest = self.options(model, &frame);
        while rest != 0 {
            let q = rest.trailing_zeros();
            rest &= rest - 1;
            best = best.min(self.ask_cost(model, known, denied, q)?);
        }
        if let Memo::Wide(costs) = &mut self.memo {
            costs.insert(key, best);
        }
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
        if let Some(choice) = self.choices.get(&(known, denied)) {
            return Ok(choice.query);
        }
        if self.choices.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit }.into());
        }
        let best = self.cost(model, known, denied)?;
        let frame = Frame::of(model, known, denied);
        let mut options = self.options(model, &frame);
        if self.kind == StrategyKind::Optimal && !self.b0_first {
            // Asking a candidate in every compatible maximal set costs
            // `c(q) + Q(K, N)` (neither answer changes the canonical state),
            // so where `c(q)` is within the tie it ties with the best
            // question and competes on the final value, as in the full
            // recursion.
            options |= frame.unknown & frame.inside_all & model.cost_within_tie();
        }
        let query = if options.count_ones() == 1 {
            options.trailing_zeros()
        } else {
            // Candidates in no compatible maximal set never enter a final
            // set, so two of them with the same cost and prior have the
            // same `W`, and the first in state order wins their tie: only
            // the first of each such class needs its `W`.
            let excluded = frame.unknown & !frame.inside_any;
            let same_class = |a: u32, b: u32| {
                let (a, b) = (a as usize, b as usize);
                model.cost[a] == model.cost[b] && model.prior[a] == model.prior[b]
            };
            let mut near_best: Vec<u32> = Vec::new();
            let mut rest = options;
            while rest != 0 {
                let q = rest.trailing_zeros();
                rest &= rest - 1;
                let shadowed = excluded >> q & 1 == 1
                    && near_best
                        .iter()
                        .any(|&p| excluded >> p & 1 == 1 && same_class(p, q));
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
        known: u64,
        denied: u64,
        value_of: &mut dyn FnMut(u64) -> Result<f64, E>,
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

/// A set of maximal sets, by index, as bits.
trait Family:
    Copy
    + Eq
    + std::hash::Hash
    + From<u8>
    + std::ops::BitAnd<Output = Self>
    + std::ops::BitOr<Output = Self>
    + std::ops::Not<Output = Self>
    + std::ops::Shl<usize, Output = Self>
{
    const WIDTH: usize;
}

impl Family for u64 {
    const WIDTH: usize = 64;
}

impl Family for u128 {
    const WIDTH: usize = 128;
}

/// The cost memo, keyed as fits the number of maximal sets.
enum Memo {
    /// Not used yet.
    Unset,
    /// At most 64 maximal sets.
    Narrow(NarrowMemo<u64>),
    /// At most 128.
    Medium(NarrowMemo<u128>),
    /// More: keyed by `(∩F, U')` and found by passes over the sets.
    Wide(FxHashMap<(u64, u64), f64>),
}

impl Memo {
    fn for_model(model: &QueryModel) -> Memo {
        match model.maximal.len() {
            n if n <= u64::WIDTH => Memo::Narrow(NarrowMemo::new(model)),
            n if n <= u128::WIDTH => Memo::Medium(NarrowMemo::new(model)),
            _ => Memo::Wide(FxHashMap::default()),
        }
    }
}

/// The cost recursion over canonical states `(F, U')` where the maximal
/// sets fit in `F`'s bits: `F` is a mask over the maximal sets and `U'` the
/// unknown candidates outside `∩F`, so a child state takes O(|U'|) bit
/// operations instead of a pass over the maximal sets.
struct NarrowMemo<F> {
    /// Per candidate, the maximal sets that contain it.
    has: Vec<F>,
    /// Per candidate, the first candidate with the same cost and prior.
    twin: Vec<u32>,
    costs: FxHashMap<(F, u64), f64>,
    /// Per family, the classes of interchangeable candidates with more
    /// than one member.
    classes: FxHashMap<F, Vec<u64>>,
}

impl<F: Family> NarrowMemo<F> {
    fn new(model: &QueryModel) -> Self {
        let has = (0..model.num_candidates)
            .map(|c| {
                let one = F::from(1);
                model
                    .maximal
                    .iter()
                    .enumerate()
                    .fold(F::from(0), |sets, (j, &m)| {
                        if m >> c & 1 == 1 {
                            sets | one << j
                        } else {
                            sets
                        }
                    })
            })
            .collect();
        let twin = (0..model.num_candidates)
            .map(|c| {
                (0..c)
                    .find(|&d| model.cost[d] == model.cost[c] && model.prior[d] == model.prior[c])
                    .unwrap_or(c) as u32
            })
            .collect();
        NarrowMemo {
            has,
            twin,
            costs: FxHashMap::default(),
            classes: FxHashMap::default(),
        }
    }

    /// `Q(K, N)`.
    fn cost(
        &mut self,
        model: &QueryModel,
        known: u64,
        denied: u64,
        limit: usize,
        b0_first: bool,
    ) -> Result<f64, StrategyTooLarge> {
        let one = F::from(1);
        let family = model
            .maximal
            .iter()
            .enumerate()
            .filter(|&(_, &m)| known & !m == 0)
            .fold(F::from(0), |sets, (j, _)| sets | one << j);
        if family == F::from(0) {
            return Ok(0.0);
        }
        let mut search = NarrowSearch {
            model,
            memo: self,
            limit,
            b0_first,
        };
        let open = search.relevant(family, model.all() & !(known | denied));
        search.cost(family, open)
    }
}

/// One run of the recursion over a [`NarrowMemo`].
struct NarrowSearch<'a, F> {
    model: &'a QueryModel,
    memo: &'a mut NarrowMemo<F>,
    limit: usize,
    /// Ask the first candidate outside `∪F` alone (uniform costs, priors).
    b0_first: bool,
}

impl<F: Family> NarrowSearch<'_, F> {
    /// The members of `unknown` outside `∩family`.
    fn relevant(&self, family: F, unknown: u64) -> u64 {
        let mut open = 0;
        let mut rest = unknown;
        while rest != 0 {
            let c = rest.trailing_zeros();
            rest &= rest - 1;
            if family & !self.memo.has[c as usize] != F::from(0) {
                open |= 1 << c;
            }
        }
        open
    }

    /// `open` with every class of interchangeable candidates (the same
    /// maximal sets within `family`, the same cost and prior) replaced by
    /// as many of that class's first members: `Q` is the same, as
    /// exchanging such candidates maps one search tree onto the other.
    fn canonical(&mut self, family: F, open: u64) -> u64 {
        let NarrowMemo {
            has, twin, classes, ..
        } = &mut *self.memo;
        let classes = classes.entry(family).or_insert_with(|| {
            let mut classes: Vec<(F, u32, u64)> = Vec::new();
            for c in 0..has.len() {
                let pattern = family & has[c];
                if pattern == family {
                    continue;
                }
                match classes
                    .iter_mut()
                    .find(|e| (e.0, e.1) == (pattern, twin[c]))
                {
                    Some(entry) => entry.2 |= 1 << c,
                    None => classes.push((pattern, twin[c], 1 << c)),
                }
            }
            classes
                .into_iter()
                .map(|(_, _, members)| members)
                .filter(|members| members.count_ones() > 1)
                .collect()
        });
        let mut canonical = open;
        for &members in classes.iter() {
            let mut count = (open & members).count_ones();
            let mut first = 0;
            let mut rest = members;
            while count > 0 {
                let low = rest & rest.wrapping_neg();
                first |= low;
                rest ^= low;
                count -= 1;
            }
            canonical = (canonical & !members) | first;
        }
        canonical
    }

    /// `Q` at a state with a nonempty family.
    fn cost(&mut self, family: F, open: u64) -> Result<f64, StrategyTooLarge> {
        let zero = F::from(0);
        let open = self.canonical(family, open);
        // Finished with `K ∪ U`: some compatible maximal set holds all of `U'`.
        let mut holding = family;
        let mut rest = open;
        while rest != 0 && holding != zero {
            holding = holding & self.memo.has[rest.trailing_zeros() as usize];
            rest &= rest - 1;
        }
        if holding != zero {
            return Ok(0.0);
        }
        if let Some(&cost) = self.memo.costs.get(&(family, open)) {
            return Ok(cost);
        }
        if self.memo.costs.len() >= self.limit {
            return Err(StrategyTooLarge { limit: self.limit });
        }
        let mut options = open;
        if self.b0_first {
            let mut rest = open;
            while rest != 0 {
                let c = rest.trailing_zeros();
                rest &= rest - 1;
                if family & self.memo.has[c as usize] == zero {
                    options = 1 << c;
                    break;
                }
            }
        }
        let mut best = f64::INFINITY;
        while options != 0 {
            let q = options.trailing_zeros();
            options &= options - 1;
            let without = open & !(1 << q);
            let narrowed = family & self.memo.has[q as usize];
            let yes = if narrowed == zero {
                0.0
            } else {
                let open = self.relevant(narrowed, without);
                self.cost(narrowed, open)?
            };
            let no = self.cost(family, without)?;
            let p = self.model.prior[q as usize];
            best = best.min(self.model.cost[q as usize] + p * yes + (1.0 - p) * no);
        }
        self.memo.costs.insert((family, open), best);
        Ok(best)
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
    in_order_cost(model, known, denied, false)
}

/// The expected cost of asking in state order until finished; with
/// `skip_useless`, a question that no answer can make matter (its
/// candidate is in every maximal set compatible with the confirmed ones) is
/// skipped.
fn in_order_cost(model: &QueryModel, known: u64, denied: u64, skip_useless: bool) -> f64 {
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
            let useless = (0..model.maximal.len())
                .all(|j| !contains(&family, j) || model.maximal[j] & (1 << q) != 0);
            if skip_useless && useless {
                *next.entry(family).or_default() += mass;
                continue;
            }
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
