//! The product model (docs/method.md) for one candidate set `X`, built only
//! where it is reachable from the start, tracking one of two memories
//! ([`Tracking`]): the visited subset `m ⊆ X` (the exact product, states
//! `(s, m)`), or the progress `i` along a fixed order of `X` (the chain
//! `(s, i)` of an ordered policy, docs/method.md, "Ordered policies past the
//! product budget"). On it: the `Safe` greatest fixpoint, the almost-sure
//! region (Prob1E), the progress ranking of that fixpoint, values by
//! topological value iteration and the optimal policy, whose [`Rule`]s
//! name their memory by its kind ([`Memory`]).
//!
//! Candidate sets are bit masks over candidate indices (`u64`), and
//! `bit_of_state[s]` is the bit of state `s` (0 for non-candidates).
//!
//! One file although it holds several steps: the construction, the
//! fixpoints, the values and the policy all read the product's private
//! layout (state kinds, the compressed action and successor arrays, each
//! state's memory as a word), and each relies on what the others
//! guarantee: only `Inner` states are expanded, state 0 is the start, a
//! `Doomed` state is safe exactly where its base state avoids the goals.
//! Split, that layout would become every file's public interface.

use rustc_hash::FxHashMap;

use super::budget::{check_deadline, BudgetExceeded, CLOCK_EVERY};
use super::components::strongly_connected_components;
use super::input::Achievement;
use super::mdp::Mdp;
use super::sets::CandidateSet;
use super::values::{solve_components, ValueModel};

/// Two action values tie when they differ by at most this share of the
/// larger (docs/method.md, Policies).
const RELATIVE_TIE: f64 = 1e-9;
/// Two action values both below this tie whatever their ratio (docs/method.md, Policies).
const TINY_VALUE: f64 = 1e-300;

/// Whether two action values tie (docs/method.md, Policies).
pub fn values_tie(a: f64, b: f64) -> bool {
    let larger = a.max(b);
    larger < TINY_VALUE || (a - b).abs() <= RELATIVE_TIE * larger
}

/// No path to `Good` along allowed actions.
pub(crate) const UNRANKED: u32 = u32::MAX;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Inner,
    Good,
    Bad,
    DeadEnd,
    /// Some member of `X` that is still needed is unreachable from here, so
    /// `Good` is too: not expanded. Safe iff the goals can be avoided
    /// forever from its base state.
    Doomed,
}

/// What lets [`Product::build`] skip states that cannot reach `Good`.
#[derive(Debug, Clone)]
pub struct Pruning {
    /// Candidates reachable from each state in `D(M)`, its own bit included.
    pub reach: Vec<u64>,
    /// The states from which the goals can be avoided forever.
    pub goal_avoiding: Vec<bool>,
}

impl Pruning {
    /// Precomputes reachability by strongly connected components (in
    /// reverse topological order, on the model's own outcome table) and the
    /// goal-avoiding region. O(V + E) bitset operations.
    pub fn new(mdp: &Mdp, bit_of_state: &[u64]) -> Pruning {
        let n = mdp.num_states;
        // A state's outcomes are contiguous in the table: its support is a
        // slice of it, so the graph needs no copy.
        let start: Vec<u32> = (0..=n)
            .map(|s| mdp.outcome_start[mdp.action_start[s] as usize])
            .collect();
        let targets = &mdp.outcome_target;
        let mut reach = vec![0u64; n];
        // Successor components come first, so their masks are final; the
        // search is iterative, so deep models cannot overflow the stack.
        for component in strongly_connected_components(&start, targets).iter() {
            let mut mask = 0u64;
            for &v in component {
                mask |= bit_of_state[v as usize];
                for &next in &targets[start[v as usize] as usize..start[v as usize + 1] as usize] {
                    mask |= reach[next as usize];
                }
            }
            for &v in component {
                reach[v as usize] = mask;
            }
        }
        Pruning {
            reach,
            goal_avoiding: super::regions::goal_avoiding_region(mdp),
        }
    }
}

/// How a product tracks what its states remember besides their base state.
#[derive(Debug, Clone, Copy)]
pub enum Tracking<'a> {
    /// The exact product's memory: the subset of `set` visited so far (a mask).
    Visited {
        /// The bit of each state (0 for non-candidates).
        bit_of_state: &'a [u64],
        /// `X`.
        set: u64,
    },
    /// An ordered policy's chain: how many members of `order` were entered
    /// in order; progress `i` moves to `i + 1` only on entering
    /// `order[i]`.
    Progress {
        /// The members, as states, in the order the policy visits them.
        order: &'a [u32],
        /// `pending[i]`: the members of `order[i..]` as a mask over
        /// candidates (`order.len() + 1` entries), see [`pending_masks`].
        pending: &'a [u64],
    },
}

/// The `pending` masks of [`Tracking::Progress`] for `order`.
pub fn pending_masks(order: &[u32], bit_of_state: &[u64]) -> Vec<u64> {
    let mut masks = vec![0u64; order.len() + 1];
    for i in (0..order.len()).rev() {
        masks[i] = masks[i + 1] | bit_of_state[order[i] as usize];
    }
    masks
}

impl Tracking<'_> {
    /// The memory on entering `s` with memory `m`.
    #[inline]
    fn enter(&self, m: u64, s: u32) -> u64 {
        match *self {
            Tracking::Visited { bit_of_state, set } => m | (bit_of_state[s as usize] & set),
            Tracking::Progress { order, .. } => match order.get(m as usize) {
                Some(&next) if next == s => m + 1,
                _ => m,
            },
        }
    }

    /// Whether every member has been accounted for.
    #[inline]
    fn complete(&self, m: u64) -> bool {
        match *self {
            Tracking::Visited { set, .. } => m == set,
            Tracking::Progress { order, .. } => m as usize == order.len(),
        }
    }

    /// The members still to be entered, as a mask over candidates.
    #[inline]
    fn pending(&self, m: u64) -> u64 {
        match *self {
            Tracking::Visited { set, .. } => set & !m,
            Tracking::Progress { pending, .. } => pending[m as usize],
        }
    }
}

/// What a policy's state remembers besides its base state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Memory {
    /// The exact policy's: the members of the set visited so far.
    Visited(CandidateSet),
    /// An ordered policy's: how many members of its order were entered in
    /// order.
    Progress(u32),
}

impl Memory {
    /// The memory a product state holds as `m`: a visited mask, or with an
    /// order, the progress along it.
    #[inline]
    pub fn of(m: u64, ordered: bool) -> Memory {
        if ordered {
            Memory::Progress(m as u32)
        } else {
            Memory::Visited(CandidateSet::from_bits(m))
        }
    }
}

/// One rule of a policy: in base state `state` with memory `memory`, take
/// base action `action` (an index into the robot model's action table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Rule {
    /// Base state.
    pub state: u32,
    /// What the policy remembers.
    pub memory: Memory,
    /// Base action index.
    pub action: u32,
}

/// The optimal policy for an achievable set (or its chain) and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// `V` at the start.
    pub value: f64,
    /// One rule for every non-absorbing product state the policy reaches,
    /// sorted by (state, memory).
    pub rules: Vec<Rule>,
    /// The order of an ordered policy (states), `None` for the exact one.
    pub order: Option<Vec<u32>>,
}

/// The reachable product model for one candidate set.
pub struct Product<'a> {
    mdp: &'a Mdp,
    base: Vec<u32>,
    memory_of: Vec<u64>,
    kind: Vec<Kind>,
    /// Product actions of state `p`: `act_start[p]..act_start[p + 1]`.
    act_start: Vec<u32>,
    /// Base action of each product action.
    act_base: Vec<u32>,
    /// Owner product state of each product action.
    act_owner: Vec<u32>,
    /// Successors of product action `a`: `succ_start[a]..succ_start[a + 1]`,
    /// parallel to the base action's outcomes.
    succ_start: Vec<u32>,
    succ: Vec<u32>,
    pruning: Option<&'a Pruning>,
    tracking: Tracking<'a>,
    deadline: Option<std::time::Instant>,
}

impl<'a> Product<'a> {
    /// Builds the product model for `set` reachable from `(s0, {})` by
    /// breadth-first search.
    ///
    /// # Complexity
    /// O(P + E_P) time and memory, `P` the reachable product states (at most
    /// `V * 2^|X|`) and `E_P` their outcomes.
    ///
    /// With `pruning`, states that cannot reach `Good` are kept as
    /// unexpanded [`Kind::Doomed`] leaves; every result is unchanged.
    pub fn build(
        mdp: &'a Mdp,
        bit_of_state: &'a [u64],
        set: u64,
        limit: usize,
        pruning: Option<&'a Pruning>,
        deadline: Option<std::time::Instant>,
    ) -> Result<Product<'a>, BudgetExceeded> {
        let tracking = Tracking::Visited { bit_of_state, set };
        Product::build_with(mdp, tracking, limit, pruning, deadline)
    }

    /// Builds the product with either tracking. O(P + E_P); a chain has at
    /// most `V * (|order| + 1)` states.
    pub fn build_with(
        mdp: &'a Mdp,
        tracking: Tracking<'a>,
        limit: usize,
        pruning: Option<&'a Pruning>,
        deadline: Option<std::time::Instant>,
    ) -> Result<Product<'a>, BudgetExceeded> {
        // A chain reaches most of its `V * (|order| + 1)` states: reserved
        // up front, its tables are written once instead of copied at every
        // doubling (reserved pages it never reaches are never touched).
        let states = match tracking {
            Tracking::Progress { order, .. } => {
                (mdp.num_states.saturating_mul(order.len() + 1)).min(limit.saturating_add(1))
            }
            Tracking::Visited { .. } => 0,
        };
        let per_state = |n: usize| n.saturating_mul(states) / mdp.num_states.max(1);
        let (actions, outcomes) = (
            per_state(mdp.num_actions()),
            per_state(mdp.outcome_target.len()),
        );
        let with_zero = |capacity: usize| {
            let mut v = Vec::with_capacity(capacity + 1);
            v.push(0);
            v
        };
        let mut product = Product {
            mdp,
            base: Vec::with_capacity(states),
            memory_of: Vec::with_capacity(states),
            kind: Vec::with_capacity(states),
            act_start: with_zero(states),
            act_base: Vec::with_capacity(actions),
            act_owner: Vec::with_capacity(actions),
            succ_start: with_zero(actions),
            succ: Vec::with_capacity(outcomes),
            pruning,
            tracking,
            deadline,
        };
        let mut index = StateIndex::new(mdp, tracking, limit);
        let start = (mdp.start, tracking.enter(0, mdp.start));
        product.intern(start, &mut index);
        let mut next = 0usize;
        while next < product.base.len() {
            if product.base.len() > limit {
                return Err(BudgetExceeded::States(limit));
            }
            if next.is_multiple_of(CLOCK_EVERY) {
                check_deadline(deadline)?;
            }
            let (s, m) = (product.base[next], product.memory_of[next]);
            if product.kind[next] == Kind::Inner {
                for a in mdp.actions(s) {
                    for o in mdp.outcomes(a) {
                        let t = mdp.outcome_target[o];
                        let q = product.intern((t, tracking.enter(m, t)), &mut index);
                        product.succ.push(q);
                    }
                    product.act_base.push(a as u32);
                    product.act_owner.push(next as u32);
                    product.succ_start.push(product.succ.len() as u32);
                }
            }
            product.act_start.push(product.act_base.len() as u32);
            next += 1;
        }
        Ok(product)
    }

    fn intern(&mut self, key: (u32, u64), index: &mut StateIndex) -> u32 {
        let q = self.base.len() as u32;
        let known = index.get_or_insert(key, q);
        if known != q {
            return known;
        }
        let (s, m) = key;
        let kind = if self.mdp.is_goal[s as usize] {
            if self.tracking.complete(m) {
                Kind::Good
            } else {
                Kind::Bad
            }
        } else if self.mdp.actions(s).is_empty() {
            Kind::DeadEnd
        } else if self
            .pruning
            .is_some_and(|p| self.tracking.pending(m) & !p.reach[s as usize] != 0)
        {
            Kind::Doomed
        } else {
            Kind::Inner
        };
        self.base.push(s);
        self.memory_of.push(m);
        self.kind.push(kind);
        q
    }

    fn memory(&self, m: u64) -> Memory {
        Memory::of(m, matches!(self.tracking, Tracking::Progress { .. }))
    }

    /// Number of reachable product states.
    pub fn len(&self) -> usize {
        self.base.len()
    }

    /// Whether the product is empty (never: it holds the start).
    pub fn is_empty(&self) -> bool {
        self.base.is_empty()
    }

    fn actions(&self, p: usize) -> std::ops::Range<usize> {
        self.act_start[p] as usize..self.act_start[p + 1] as usize
    }

    fn successors(&self, a: usize) -> &[u32] {
        &self.succ[self.succ_start[a] as usize..self.succ_start[a + 1] as usize]
    }

    fn probabilities(&self, a: usize) -> &[f64] {
        &self.mdp.outcome_prob[self.mdp.outcomes(self.act_base[a] as usize)]
    }

    /// Reverse adjacency: for each product state, the product actions that
    /// can lead to it. O(P + E_P).
    fn predecessors(&self) -> Predecessors {
        let mut start = vec![0u32; self.len() + 1];
        for &q in &self.succ {
            start[q as usize + 1] += 1;
        }
        for i in 0..self.len() {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut actions = vec![0u32; self.succ.len()];
        for a in 0..self.act_base.len() {
            for &q in self.successors(a) {
                actions[fill[q as usize] as usize] = a as u32;
                fill[q as usize] += 1;
            }
        }
        Predecessors { start, actions }
    }

    /// The actions allowed by the achievability test of `mode` (their whole
    /// support stays in `Safe`, or in the almost-sure region, taken from a
    /// state of that region), the region, and each state's progress rank:
    /// the length of a shortest path to `Good` along allowed actions
    /// ([`UNRANKED`] if none). In mode `almost_sure` that is the attractor
    /// rank of the last round of the Prob1E fixpoint.
    ///
    /// # Complexity
    /// `Safe` is a worklist fixpoint in O(P + E_P). Prob1E repeats a backward
    /// search until the region is stable: O(P · (P + E_P)) worst case, a few
    /// rounds in practice.
    fn fixpoint(&self, mode: Achievement) -> Fixpoint {
        let preds = self.predecessors();
        let n = self.len();
        let mut region: Vec<bool> = (0..n)
            .map(|p| match self.kind[p] {
                Kind::Bad => false,
                Kind::Doomed => self.doomed_is_safe(p),
                _ => true,
            })
            .collect();
        let mut allowed = vec![true; self.act_base.len()];
        let mut alive: Vec<u32> = (0..n).map(|p| self.actions(p).len() as u32).collect();
        let mut queue: Vec<u32> = (0..n as u32).filter(|&p| !region[p as usize]).collect();
        while let Some(q) = queue.pop() {
            for &a in preds.of(q as usize) {
                if std::mem::replace(&mut allowed[a as usize], false) {
                    let p = self.act_owner[a as usize] as usize;
                    alive[p] -= 1;
                    if alive[p] == 0 && region[p] {
                        region[p] = false;
                        queue.push(p as u32);
                    }
                }
            }
        }
        drop(alive);
        if mode == Achievement::AlmostSure {
            self.refine_almost_sure(&mut region, &mut allowed, &preds);
        }
        for (a, ok) in allowed.iter_mut().enumerate() {
            *ok = *ok && region[self.act_owner[a] as usize];
        }
        let rank = self.ranks(&allowed, &preds);
        Fixpoint {
            region,
            allowed,
            rank,
        }
    }

    /// Breadth-first distances to `Good` backwards along allowed actions.
    fn ranks(&self, allowed: &[bool], preds: &Predecessors) -> Vec<u32> {
        let mut rank = vec![UNRANKED; self.len()];
        let mut queue = std::collections::VecDeque::new();
        for (p, kind) in self.kind.iter().enumerate() {
            if *kind == Kind::Good {
                rank[p] = 0;
                queue.push_back(p as u32);
            }
        }
        while let Some(q) = queue.pop_front() {
            for &a in preds.of(q as usize) {
                let p = self.act_owner[a as usize] as usize;
                if allowed[a as usize] && rank[p] == UNRANKED {
                    rank[p] = rank[q as usize] + 1;
                    queue.push_back(p as u32);
                }
            }
        }
        rank
    }

    fn doomed_is_safe(&self, p: usize) -> bool {
        self.pruning
            .is_some_and(|pr| pr.goal_avoiding[self.base[p] as usize])
    }

    /// Shrinks `Safe` to the states that reach `Good` with probability 1 by
    /// actions staying in the region (the Prob1E greatest fixpoint).
    fn refine_almost_sure(&self, region: &mut [bool], allowed: &mut [bool], preds: &Predecessors) {
        let n = self.len();
        let mut reach = vec![false; n];
        let mut queue = Vec::new();
        loop {
            reach.iter_mut().for_each(|r| *r = false);
            for p in 0..n {
                if self.kind[p] == Kind::Good && region[p] {
                    reach[p] = true;
                    queue.push(p as u32);
                }
            }
            while let Some(q) = queue.pop() {
                for &a in preds.of(q as usize) {
                    let p = self.act_owner[a as usize] as usize;
                    if allowed[a as usize] && region[p] && !reach[p] {
                        reach[p] = true;
                        queue.push(p as u32);
                    }
                }
            }
            let mut changed = false;
            for q in 0..n {
                if region[q] && !reach[q] {
                    region[q] = false;
                    changed = true;
                    for &a in preds.of(q) {
                        allowed[a as usize] = false;
                    }
                }
            }
            if !changed {
                return;
            }
        }
    }

    /// Whether the set (or chain) is achievable in `mode`: the start is in
    /// the region and, in mode `possible`, reaches `Good` along allowed
    /// actions (in mode `almost_sure` the region guarantees it).
    pub fn achievable(&self, mode: Achievement) -> bool {
        let fixpoint = self.fixpoint(mode);
        fixpoint.region[0] && fixpoint.rank[0] != UNRANKED
    }

    /// Forward search from the start along allowed actions. O(P + E_P).
    fn reachable_order(&self, allowed: &[bool]) -> Vec<u32> {
        let mut seen = vec![false; self.len()];
        let mut order = vec![0u32];
        seen[0] = true;
        let mut next = 0;
        while next < order.len() {
            let p = order[next] as usize;
            next += 1;
            for a in self.actions(p) {
                if !allowed[a] {
                    continue;
                }
                for &q in self.successors(a) {
                    if !seen[q as usize] {
                        seen[q as usize] = true;
                        order.push(q);
                    }
                }
            }
        }
        order
    }

    fn action_value(&self, a: usize, values: &[f64], discount: f64) -> f64 {
        let expected: f64 = self
            .successors(a)
            .iter()
            .zip(self.probabilities(a))
            .map(|(&q, &p)| p * values[q as usize])
            .sum();
        discount * expected
    }

    /// The value and optimal policy of an achievable set (or chain), `None`
    /// if it is not achievable in `mode`.
    ///
    /// # Complexity
    /// The fixpoint, then topological value iteration over the allowed
    /// sub-model reachable from the start (see [`solve_components`]):
    /// O(E_P) on its acyclic parts.
    pub fn solve(
        &self,
        mode: Achievement,
        discount: f64,
    ) -> Result<Option<Solution>, BudgetExceeded> {
        let fixpoint = self.fixpoint(mode);
        if !fixpoint.region[0] || fixpoint.rank[0] == UNRANKED {
            return Ok(None);
        }
        let order = self.reachable_order(&fixpoint.allowed);
        let mut values = vec![0.0f64; self.len()];
        for &p in &order {
            if self.kind[p as usize] == Kind::Good {
                values[p as usize] = 1.0;
            }
        }
        let inner: Vec<u32> = order
            .into_iter()
            .filter(|&p| self.kind[p as usize] == Kind::Inner)
            .collect();
        let model = AllowedModel {
            product: self,
            allowed: &fixpoint.allowed,
            rank: &fixpoint.rank,
            discount,
        };
        solve_components(&model, &inner, &mut values, self.deadline)?;
        Ok(Some(Solution {
            value: values[0],
            rules: self.greedy_policy(&fixpoint, &values, discount),
            order: match self.tracking {
                Tracking::Visited { .. } => None,
                Tracking::Progress { order, .. } => Some(order.to_vec()),
            },
        }))
    }

    /// The greedy policy on `values`, listed for every non-absorbing state
    /// it reaches. Among actions whose values tie with the best
    /// ([`values_tie`]), the first that makes progress toward `Good` (a
    /// successor of lower rank) wins, so the policy reaches `Good` even
    /// where values underflow; otherwise the first of the best.
    fn greedy_policy(&self, fixpoint: &Fixpoint, values: &[f64], discount: f64) -> Vec<Rule> {
        let (allowed, rank) = (&fixpoint.allowed, &fixpoint.rank);
        let mut seen = vec![false; self.len()];
        let mut stack = vec![0u32];
        seen[0] = true;
        let mut rules = Vec::new();
        while let Some(p) = stack.pop() {
            let p = p as usize;
            if self.kind[p] == Kind::Doomed {
                self.goal_avoiding_rules(p, &mut rules);
                continue;
            }
            if self.kind[p] != Kind::Inner {
                continue;
            }
            let a = self.best_action(p, allowed, rank, values, discount);
            rules.push(Rule {
                state: self.base[p],
                memory: self.memory(self.memory_of[p]),
                action: self.act_base[a],
            });
            for &q in self.successors(a) {
                if !std::mem::replace(&mut seen[q as usize], true) {
                    stack.push(q);
                }
            }
        }
        rules.sort_unstable();
        rules.dedup();
        rules
    }

    fn best_action(
        &self,
        p: usize,
        allowed: &[bool],
        rank: &[u32],
        values: &[f64],
        discount: f64,
    ) -> usize {
        // Two passes over the actions instead of a list of their values:
        // this runs once for every state of chains of millions.
        let value = |a: usize| self.action_value(a, values, discount);
        let top = self
            .actions(p)
            .filter(|&a| allowed[a])
            .map(value)
            .fold(f64::NEG_INFINITY, f64::max);
        let progresses = |a: usize| {
            rank[p] != UNRANKED
                && self
                    .successors(a)
                    .iter()
                    .any(|&q| rank[q as usize] < rank[p])
        };
        let mut first_tied = None;
        for a in self.actions(p).filter(|&a| allowed[a]) {
            if !values_tie(value(a), top) {
                continue;
            }
            if progresses(a) {
                return a;
            }
            first_tied.get_or_insert(a);
        }
        first_tied.expect("every reachable state of the allowed model has an action")
    }

    /// Rules from a safe doomed state on: the first action that keeps to
    /// the goal-avoiding region, for every state that choice reaches.
    fn goal_avoiding_rules(&self, p: usize, rules: &mut Vec<Rule>) {
        let Some(pruning) = self.pruning else { return };
        let region = &pruning.goal_avoiding;
        let mut seen: rustc_hash::FxHashSet<(u32, u64)> = Default::default();
        let mut stack = vec![(self.base[p], self.memory_of[p])];
        seen.insert(stack[0]);
        while let Some((s, m)) = stack.pop() {
            let Some(a) = self.mdp.actions(s).find(|&a| {
                self.mdp
                    .outcomes(a)
                    .all(|o| region[self.mdp.outcome_target[o] as usize])
            }) else {
                continue; // a dead end
            };
            rules.push(Rule {
                state: s,
                memory: self.memory(m),
                action: a as u32,
            });
            for o in self.mdp.outcomes(a) {
                let t = self.mdp.outcome_target[o];
                let next = (t, self.tracking.enter(m, t));
                if seen.insert(next) {
                    stack.push(next);
                }
            }
        }
    }
}

/// The product state of each (base state, memory) met so far.
enum StateIndex {
    /// For visited sets, which are sparse among the subsets.
    Hashed(FxHashMap<(u32, u64), u32>),
    /// For a chain's progress, which is dense: `slots[i * states + s]`,
    /// `u32::MAX` where not met (one layer's states together: a search
    /// within a layer meets neighbouring states).
    Dense { states: usize, slots: Vec<u32> },
}

/// Most index slots a chain's dense index may take per state its limit
/// allows, and at most (4 bytes each).
const DENSE_SLOTS_PER_STATE: usize = 4;
const DENSE_SLOTS: usize = 1 << 25;

impl StateIndex {
    fn new(mdp: &Mdp, tracking: Tracking<'_>, limit: usize) -> StateIndex {
        if let Tracking::Progress { order, .. } = tracking {
            let layers = order.len() + 1;
            let slots = mdp.num_states.saturating_mul(layers);
            // A chain is found by a hash lookup per outcome otherwise: the
            // slots cost little next to the states they may hold.
            if slots <= limit.saturating_mul(DENSE_SLOTS_PER_STATE).min(DENSE_SLOTS) {
                return StateIndex::Dense {
                    states: mdp.num_states,
                    slots: vec![u32::MAX; slots],
                };
            }
        }
        StateIndex::Hashed(FxHashMap::default())
    }

    /// The product state of `key`, which becomes `fresh` if it has none.
    #[inline]
    fn get_or_insert(&mut self, key: (u32, u64), fresh: u32) -> u32 {
        match self {
            StateIndex::Hashed(map) => *map.entry(key).or_insert(fresh),
            StateIndex::Dense { states, slots } => {
                let slot = &mut slots[key.1 as usize * *states + key.0 as usize];
                if *slot == u32::MAX {
                    *slot = fresh;
                }
                *slot
            }
        }
    }
}

/// The product actions that lead into each product state.
struct Predecessors {
    start: Vec<u32>,
    actions: Vec<u32>,
}

impl Predecessors {
    fn of(&self, q: usize) -> &[u32] {
        &self.actions[self.start[q] as usize..self.start[q + 1] as usize]
    }
}

/// The result of the achievability fixpoint on one product.
struct Fixpoint {
    region: Vec<bool>,
    allowed: Vec<bool>,
    rank: Vec<u32>,
}

/// The allowed sub-model of a product, as the value solver sees it.
struct AllowedModel<'p, 'a> {
    product: &'p Product<'a>,
    allowed: &'p [bool],
    rank: &'p [u32],
    discount: f64,
}

impl ValueModel for AllowedModel<'_, '_> {
    fn discount(&self) -> f64 {
        self.discount
    }

    fn rank(&self, p: u32) -> u32 {
        self.rank[p as usize]
    }

    fn actions(&self, p: u32) -> impl Iterator<Item = (&[u32], &[f64])> {
        self.product
            .actions(p as usize)
            .filter(|&a| self.allowed[a])
            .map(|a| (self.product.successors(a), self.product.probabilities(a)))
    }
}
