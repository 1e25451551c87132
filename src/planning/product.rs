//! The product model of SPEC 3 for one candidate set `X`: states `(s, m)`
//! with `m ⊆ X` the candidates visited so far, built only where it is
//! reachable from `(s0, {})`. On it: the `Safe` greatest fixpoint, the
//! almost-sure region (Prob1E), values by value iteration and the optimal
//! policy.
//!
//! Candidate sets are bit masks over candidate indices (`u64`), and
//! `bit_of_state[s]` is the bit of state `s` (0 for non-candidates), so
//! entering `s'` maps `m` to `m | (bit_of_state[s'] & X)`.

use rustc_hash::FxHashMap;

use super::input::Achievement;
use super::mdp::Mdp;

/// Value iteration stops when no value moves by more than this; with
/// Gauss-Seidel sweeps and `gamma <= 0.99` the error is then below 1e-10.
pub const VALUE_TOLERANCE: f64 = 1e-13;
/// Two action values closer than this are a tie (the first action wins).
const ACTION_TIE: f64 = 1e-12;
/// Safety net on value iteration sweeps.
const MAX_SWEEPS: usize = 1_000_000;

/// A product computation hit one of its limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ProductLimit {
    /// The product grew past its budget of states.
    #[error("the product model exceeds {0} states")]
    States(usize),
    /// The deadline passed.
    #[error("the computation ran out of time")]
    Deadline,
}

/// How many states or sweeps pass between two looks at the clock.
const CLOCK_EVERY: usize = 4096;

fn check_deadline(deadline: Option<std::time::Instant>) -> Result<(), ProductLimit> {
    match deadline {
        Some(d) if std::time::Instant::now() > d => Err(ProductLimit::Deadline),
        _ => Ok(()),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Inner,
    Good,
    Bad,
    DeadEnd,
    /// Some unvisited member of `X` is unreachable from here, so `Good` is
    /// too: not expanded. Safe iff the goals can be avoided forever from
    /// its base state.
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
    /// Precomputes reachability by strongly connected components
    /// (petgraph's Kosaraju, reverse topological order) and the
    /// goal-avoiding region. O(V + E) bitset operations.
    pub fn new(mdp: &Mdp, bit_of_state: &[u64]) -> Pruning {
        use petgraph::graph::{DiGraph, NodeIndex};
        let n = mdp.num_states;
        let mut graph: DiGraph<(), ()> = DiGraph::with_capacity(n, mdp.outcome_target.len());
        for _ in 0..n {
            graph.add_node(());
        }
        for s in 0..n as u32 {
            for a in mdp.actions(s) {
                for o in mdp.outcomes(a) {
                    graph.add_edge(
                        NodeIndex::new(s as usize),
                        NodeIndex::new(mdp.outcome_target[o] as usize),
                        (),
                    );
                }
            }
        }
        let mut reach = vec![0u64; n];
        // Successor components come first (post order), so their masks are
        // final. Kosaraju's search is iterative: deep models cannot
        // overflow the stack, which Tarjan's recursion in petgraph can.
        for component in petgraph::algo::kosaraju_scc(&graph) {
            let mut mask = 0u64;
            for node in &component {
                mask |= bit_of_state[node.index()];
                for next in graph.neighbors(*node) {
                    mask |= reach[next.index()];
                }
            }
            for node in &component {
                reach[node.index()] = mask;
            }
        }
        Pruning {
            reach,
            goal_avoiding: super::achievability::goal_avoiding_region(mdp),
        }
    }
}

/// One rule of a policy: in base state `state` with `visited` seen, take
/// base action `action` (an index into the robot model's action table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Rule {
    /// Base state.
    pub state: u32,
    /// Candidates visited so far (mask over candidate indices).
    pub visited: u64,
    /// Base action index.
    pub action: u32,
}

/// The optimal policy for an achievable set and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// `V(s0, {})`.
    pub value: f64,
    /// One rule for every non-absorbing product state the policy reaches,
    /// sorted by (state, visited).
    pub rules: Vec<Rule>,
}

/// The reachable product model for one candidate set.
pub struct Product<'a> {
    mdp: &'a Mdp,
    base: Vec<u32>,
    visited: Vec<u64>,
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
    bit_of_state: &'a [u64],
    set: u64,
    deadline: Option<std::time::Instant>,
}

impl<'a> Product<'a> {
    /// Builds the product reachable from `(s0, {})` by breadth-first search.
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
    ) -> Result<Product<'a>, ProductLimit> {
        let mut product = Product {
            mdp,
            base: Vec::new(),
            visited: Vec::new(),
            kind: Vec::new(),
            act_start: vec![0],
            act_base: Vec::new(),
            act_owner: Vec::new(),
            succ_start: vec![0],
            succ: Vec::new(),
            pruning,
            bit_of_state,
            set,
            deadline,
        };
        let mut index: FxHashMap<(u32, u64), u32> = FxHashMap::default();
        let start = (mdp.start, bit_of_state[mdp.start as usize] & set);
        product.intern(start, set, &mut index);
        let mut next = 0usize;
        while next < product.base.len() {
            if product.base.len() > limit {
                return Err(ProductLimit::States(limit));
            }
            if next.is_multiple_of(CLOCK_EVERY) {
                check_deadline(deadline)?;
            }
            let (s, m) = (product.base[next], product.visited[next]);
            if product.kind[next] == Kind::Inner {
                for a in mdp.actions(s) {
                    for o in mdp.outcomes(a) {
                        let t = mdp.outcome_target[o];
                        let key = (t, m | (bit_of_state[t as usize] & set));
                        let q = product.intern(key, set, &mut index);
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

    fn intern(&mut self, key: (u32, u64), set: u64, index: &mut FxHashMap<(u32, u64), u32>) -> u32 {
        if let Some(&q) = index.get(&key) {
            return q;
        }
        let q = self.base.len() as u32;
        let (s, m) = key;
        let kind = if self.mdp.is_goal[s as usize] {
            if m == set {
                Kind::Good
            } else {
                Kind::Bad
            }
        } else if self.mdp.actions(s).is_empty() {
            Kind::DeadEnd
        } else if self
            .pruning
            .is_some_and(|p| set & !m & !p.reach[s as usize] != 0)
        {
            Kind::Doomed
        } else {
            Kind::Inner
        };
        self.base.push(s);
        self.visited.push(m);
        self.kind.push(kind);
        index.insert(key, q);
        q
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

    /// Reverse adjacency: for each product state, the product actions that
    /// can lead to it. O(P + E_P).
    fn predecessors(&self) -> (Vec<u32>, Vec<u32>) {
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
        (start, actions)
    }

    /// The actions allowed by the achievability test of `mode`: their whole
    /// support stays in `Safe` (possible) or in the almost-sure region
    /// (almost_sure), taken from a state of that region. Also returns the
    /// region.
    ///
    /// # Complexity
    /// `Safe` is a worklist fixpoint in O(P + E_P). Prob1E repeats a backward
    /// search until the region is stable: O(P · (P + E_P)) worst case, a few
    /// rounds in practice.
    pub fn allowed_actions(&self, mode: Achievement) -> (Vec<bool>, Vec<bool>) {
        let (pred_start, pred) = self.predecessors();
        let preds = |q: usize| &pred[pred_start[q] as usize..pred_start[q + 1] as usize];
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
            for &a in preds(q as usize) {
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
        if mode == Achievement::AlmostSure {
            self.refine_almost_sure(&mut region, &mut allowed, preds);
        }
        for (a, ok) in allowed.iter_mut().enumerate() {
            *ok = *ok && region[self.act_owner[a] as usize];
        }
        (region, allowed)
    }

    fn visited_bit(&self, s: u32) -> u64 {
        self.bit_of_state[s as usize] & self.set
    }

    fn doomed_is_safe(&self, p: usize) -> bool {
        self.pruning
            .is_some_and(|pr| pr.goal_avoiding[self.base[p] as usize])
    }

    /// Shrinks `Safe` to the states that reach `Good` with probability 1 by
    /// actions staying in the region (the Prob1E greatest fixpoint).
    fn refine_almost_sure<'p>(
        &self,
        region: &mut [bool],
        allowed: &mut [bool],
        preds: impl Fn(usize) -> &'p [u32],
    ) {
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
                for &a in preds(q as usize) {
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
                    for &a in preds(q) {
                        allowed[a as usize] = false;
                    }
                }
            }
            if !changed {
                return;
            }
        }
    }

    /// Whether the set is achievable in `mode`. See [`Self::allowed_actions`].
    pub fn achievable(&self, mode: Achievement) -> bool {
        let (region, allowed) = self.allowed_actions(mode);
        if !region[0] {
            return false;
        }
        match mode {
            Achievement::AlmostSure => true,
            Achievement::Possible => self.reaches_good(&allowed),
        }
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

    fn reaches_good(&self, allowed: &[bool]) -> bool {
        self.reachable_order(allowed)
            .iter()
            .any(|&p| self.kind[p as usize] == Kind::Good)
    }

    fn action_value(&self, a: usize, values: &[f64], discount: f64) -> f64 {
        let base = self.act_base[a] as usize;
        let probs = &self.mdp.outcome_prob[self.mdp.outcomes(base)];
        let expected: f64 = self
            .successors(a)
            .iter()
            .zip(probs)
            .map(|(&q, &p)| p * values[q as usize])
            .sum();
        discount * expected
    }

    /// The value and optimal policy of an achievable set, `None` if the set
    /// is not achievable in `mode`.
    ///
    /// # Complexity
    /// Gauss-Seidel value iteration over the allowed sub-model in reverse
    /// breadth-first order: O(sweeps · E_P), where sweeps is 1 on acyclic
    /// parts and at most log(tolerance)/log(gamma) elsewhere.
    pub fn solve(
        &self,
        mode: Achievement,
        discount: f64,
    ) -> Result<Option<Solution>, ProductLimit> {
        let (region, allowed) = self.allowed_actions(mode);
        if !region[0] || (mode == Achievement::Possible && !self.reaches_good(&allowed)) {
            return Ok(None);
        }
        let order = self.reachable_order(&allowed);
        let mut values = vec![0.0f64; self.len()];
        for &p in &order {
            if self.kind[p as usize] == Kind::Good {
                values[p as usize] = 1.0;
            }
        }
        // Visited sets only grow, so every successor of a state lies in its
        // own layer (same visited set) or in a layer with more members.
        // Solving layers from the fullest down, each to convergence, gives
        // each layer final successors and sweeps no layer twice.
        let mut inner: Vec<u32> = order
            .iter()
            .rev()
            .copied()
            .filter(|&p| self.kind[p as usize] == Kind::Inner)
            .collect();
        inner.sort_by_key(|&p| {
            let m = self.visited[p as usize];
            (std::cmp::Reverse(m.count_ones()), std::cmp::Reverse(m))
        });
        let mut swept = 0usize;
        for layer in inner.chunk_by(|&a, &b| self.visited[a as usize] == self.visited[b as usize]) {
            for _ in 0..MAX_SWEEPS {
                swept += layer.len();
                if swept > CLOCK_EVERY {
                    swept = 0;
                    check_deadline(self.deadline)?;
                }
                let mut delta = 0.0f64;
                for &p in layer {
                    let p = p as usize;
                    let best = self
                        .actions(p)
                        .filter(|&a| allowed[a])
                        .map(|a| self.action_value(a, &values, discount))
                        .fold(0.0f64, f64::max);
                    delta = delta.max((best - values[p]).abs());
                    values[p] = best;
                }
                if delta <= VALUE_TOLERANCE {
                    break;
                }
            }
        }
        Ok(Some(Solution {
            value: values[0],
            rules: self.greedy_policy(&allowed, &values, discount),
        }))
    }

    /// The greedy policy on `values`, ties to the first action, listed for
    /// every non-absorbing state it reaches.
    fn greedy_policy(&self, allowed: &[bool], values: &[f64], discount: f64) -> Vec<Rule> {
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
            let mut best: Option<(usize, f64)> = None;
            for a in self.actions(p).filter(|&a| allowed[a]) {
                let v = self.action_value(a, values, discount);
                if best.is_none_or(|(_, b)| v > b + ACTION_TIE) {
                    best = Some((a, v));
                }
            }
            let (a, _) = best.expect("every reachable state of the allowed model has an action");
            rules.push(Rule {
                state: self.base[p],
                visited: self.visited[p],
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

    /// Rules from a safe doomed state on: the first action that keeps to
    /// the goal-avoiding region, for every state that choice reaches.
    fn goal_avoiding_rules(&self, p: usize, rules: &mut Vec<Rule>) {
        let Some(pruning) = self.pruning else { return };
        let region = &pruning.goal_avoiding;
        let set_bits = |t: u32, m: u64| m | (self.visited_bit(t));
        let mut seen: rustc_hash::FxHashSet<(u32, u64)> = Default::default();
        let mut stack = vec![(self.base[p], self.visited[p])];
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
                visited: m,
                action: a as u32,
            });
            for o in self.mdp.outcomes(a) {
                let t = self.mdp.outcome_target[o];
                let next = (t, set_bits(t, m));
                if seen.insert(next) {
                    stack.push(next);
                }
            }
        }
    }
}
