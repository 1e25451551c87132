//! Slow, obviously-correct reference implementations, written from the
//! definitions in docs/method.md and sharing no code with the crate.

use std::collections::{HashMap, HashSet, VecDeque};

/// A tiny goal MDP: `actions[s]` lists actions, each a list of (target, probability).
#[derive(Debug, Clone)]
pub struct Tiny {
    pub n: usize,
    pub start: usize,
    pub goal: Vec<bool>,
    pub actions: Vec<Vec<Vec<(usize, f64)>>>,
}

impl Tiny {
    fn edges(&self, s: usize) -> impl Iterator<Item = usize> + '_ {
        let absorbing = self.goal[s];
        self.actions[s]
            .iter()
            .filter(move |_| !absorbing)
            .flat_map(|a| a.iter().map(|&(t, _)| t))
    }

    /// Goal reachable from the start while never entering `avoid`.
    pub fn goal_reachable_avoiding(&self, avoid: Option<usize>) -> bool {
        if Some(self.start) == avoid {
            return false;
        }
        let mut seen = vec![false; self.n];
        let mut stack = vec![self.start];
        seen[self.start] = true;
        while let Some(s) = stack.pop() {
            if self.goal[s] {
                return true;
            }
            for t in self.edges(s) {
                if Some(t) != avoid && !seen[t] {
                    seen[t] = true;
                    stack.push(t);
                }
            }
        }
        false
    }

    /// Bottlenecks by definition: removing `s` disconnects the start from every goal.
    pub fn bottlenecks(&self) -> Vec<usize> {
        (0..self.n)
            .filter(|&s| !self.goal_reachable_avoiding(Some(s)))
            .collect()
    }
}

/// Result of the exhaustive search for one set.
#[derive(Debug, Clone, Copy)]
pub struct Exhaustive {
    pub achievable: bool,
    pub value: f64,
}

type PState = (usize, Vec<usize>);

/// Exhaustive search over every memoryless deterministic policy of the
/// product for `set` (state indices). `None` when there are too many.
pub fn exhaustive(
    model: &Tiny,
    set: &[usize],
    almost_sure: bool,
    discount: f64,
    max_policies: u64,
) -> Option<Exhaustive> {
    let enter = |m: &Vec<usize>, t: usize| -> Vec<usize> {
        let mut m = m.clone();
        if set.contains(&t) && !m.contains(&t) {
            m.push(t);
            m.sort_unstable();
        }
        m
    };
    let full: Vec<usize> = {
        let mut f = set.to_vec();
        f.sort_unstable();
        f
    };
    let start: PState = (model.start, enter(&Vec::new(), model.start));
    // Every product state reachable under some policy.
    let mut index: HashMap<PState, usize> = HashMap::new();
    let mut states: Vec<PState> = vec![start.clone()];
    index.insert(start, 0);
    let mut i = 0;
    while i < states.len() {
        let (s, m) = states[i].clone();
        i += 1;
        if model.goal[s] {
            continue;
        }
        for a in &model.actions[s] {
            for &(t, _) in a {
                let q = (t, enter(&m, t));
                if !index.contains_key(&q) {
                    index.insert(q.clone(), states.len());
                    states.push(q);
                }
            }
        }
    }
    let deciding: Vec<usize> = (0..states.len())
        .filter(|&p| !model.goal[states[p].0] && !model.actions[states[p].0].is_empty())
        .collect();
    let mut combos: u64 = 1;
    for &p in &deciding {
        combos = combos.checked_mul(model.actions[states[p].0].len() as u64)?;
        if combos > max_policies {
            return None;
        }
    }
    let mut best = Exhaustive {
        achievable: false,
        value: 0.0,
    };
    let mut choice = vec![0usize; states.len()];
    for code in 0..combos {
        let mut c = code;
        for &p in &deciding {
            let k = model.actions[states[p].0].len() as u64;
            choice[p] = (c % k) as usize;
            c /= k;
        }
        // The policy's chain from the start.
        let succ = |p: usize| -> Vec<(usize, f64)> {
            let (s, m) = &states[p];
            if model.goal[*s] || model.actions[*s].is_empty() {
                return Vec::new();
            }
            model.actions[*s][choice[p]]
                .iter()
                .map(|&(t, pr)| (index[&(t, enter(m, t))], pr))
                .collect()
        };
        let mut reached = vec![false; states.len()];
        let mut queue = VecDeque::from([0usize]);
        reached[0] = true;
        while let Some(p) = queue.pop_front() {
            for (q, _) in succ(p) {
                if !reached[q] {
                    reached[q] = true;
                    queue.push_back(q);
                }
            }
        }
        let is_good = |p: usize| model.goal[states[p].0] && states[p].1 == full;
        let is_bad = |p: usize| model.goal[states[p].0] && states[p].1 != full;
        if (0..states.len()).any(|p| reached[p] && is_bad(p)) {
            continue;
        }
        if !(0..states.len()).any(|p| reached[p] && is_good(p)) {
            continue;
        }
        if almost_sure {
            // Every reached state must be able to reach Good in the chain.
            let mut can: HashSet<usize> = (0..states.len())
                .filter(|&p| reached[p] && is_good(p))
                .collect();
            loop {
                let before = can.len();
                for (p, &was_reached) in reached.iter().enumerate() {
                    if was_reached
                        && !can.contains(&p)
                        && succ(p).iter().any(|(q, _)| can.contains(q))
                    {
                        can.insert(p);
                    }
                }
                if can.len() == before {
                    break;
                }
            }
            if (0..states.len()).any(|p| reached[p] && !can.contains(&p)) {
                continue;
            }
        }
        let value = chain_value(states.len(), &succ, &is_good, discount)[0];
        best.achievable = true;
        best.value = best.value.max(value);
    }
    Some(best)
}

/// `E[gamma^T]` of reaching `good` in a Markov chain, exactly: the linear
/// system `v = γ P v` (with `v = 1` on `good`) by Gaussian elimination, so
/// discounts near 1 are as right as near 0.
pub fn chain_value(
    n: usize,
    succ: &dyn Fn(usize) -> Vec<(usize, f64)>,
    good: &dyn Fn(usize) -> bool,
    discount: f64,
) -> Vec<f64> {
    let edges: Vec<Vec<(usize, f64)>> = (0..n).map(succ).collect();
    solve_pinned(&edges, discount, &|p| good(p).then_some(1.0), &|_| 0.0)
}

/// Value of an ordered policy (docs/method.md): rules by `(state, progress)`, where
/// progress `i` moves to `i + 1` only on entering `order[i]`; `None` if a
/// reached state has no rule or a goal is entered before the order is done.
pub fn ordered_policy_value(
    model: &Tiny,
    order: &[usize],
    rules: &HashMap<(usize, usize), usize>,
    discount: f64,
) -> Option<f64> {
    let enter = |i: &usize, t: usize| if order.get(*i) == Some(&t) { i + 1 } else { *i };
    let complete = |i: &usize| *i == order.len();
    let chain = rule_chain(model, 0, &enter, &complete, &|s, i| {
        rules.get(&(s, *i)).copied()
    })?;
    if chain.reaches_bad {
        return None;
    }
    Some(chain.value(discount))
}

/// Value of a policy given as a rule table `(state, visited states) -> action index`.
pub fn policy_value(
    model: &Tiny,
    set: &[usize],
    rules: &HashMap<(usize, Vec<usize>), usize>,
    discount: f64,
) -> f64 {
    visited_chain(model, set, rules).value(discount)
}

/// What a person reads about a policy, from its chain: the chance of
/// reaching `Good`, the expected steps given that it is reached, and the
/// most probable route (base states, consecutive repeats once).
#[derive(Debug, Clone, PartialEq)]
pub struct BruteBehaviour {
    pub reach: f64,
    pub steps: Option<f64>,
    pub route: Vec<usize>,
}

/// [`BruteBehaviour`] of a policy given as `(state, visited states) -> action index`.
pub fn policy_behaviour(
    model: &Tiny,
    set: &[usize],
    rules: &HashMap<(usize, Vec<usize>), usize>,
) -> BruteBehaviour {
    visited_chain(model, set, rules).behaviour()
}

/// The chain of a policy whose memory is the sorted list of visited members
/// of `set`.
fn visited_chain(
    model: &Tiny,
    set: &[usize],
    rules: &HashMap<(usize, Vec<usize>), usize>,
) -> RuleChain {
    let mut full = set.to_vec();
    full.sort_unstable();
    let enter = |m: &Vec<usize>, t: usize| -> Vec<usize> {
        let mut m = m.clone();
        if set.contains(&t) && !m.contains(&t) {
            m.push(t);
            m.sort_unstable();
        }
        m
    };
    let complete = |m: &Vec<usize>| *m == full;
    let rule = |s: usize, m: &Vec<usize>| Some(rules[&(s, m.clone())]);
    rule_chain(model, Vec::new(), &enter, &complete, &rule).expect("every reached state has a rule")
}

/// [`BruteBehaviour`] of an ordered policy given as `(state, progress) -> action index`.
pub fn ordered_policy_behaviour(
    model: &Tiny,
    order: &[usize],
    rules: &HashMap<(usize, usize), usize>,
) -> BruteBehaviour {
    let enter = |i: &usize, t: usize| if order.get(*i) == Some(&t) { i + 1 } else { *i };
    let complete = |i: &usize| *i == order.len();
    rule_chain(model, 0, &enter, &complete, &|s, i| {
        rules.get(&(s, *i)).copied()
    })
    .expect("every reached state has a rule")
    .behaviour()
}

/// Solves `z_p = rhs(p) + γ Σ_q P(p, q) z_q` where `pinned(p)` is `None`, with
/// `z_p` fixed elsewhere, by Gauss-Jordan elimination on the whole chain.
fn solve_pinned(
    edges: &[Vec<(usize, f64)>],
    discount: f64,
    pinned: &dyn Fn(usize) -> Option<f64>,
    rhs: &dyn Fn(usize) -> f64,
) -> Vec<f64> {
    let n = edges.len();
    let mut a = vec![vec![0.0f64; n + 1]; n];
    for (p, row) in a.iter_mut().enumerate() {
        row[p] = 1.0;
        if let Some(value) = pinned(p) {
            row[n] = value;
            continue;
        }
        // `1 − γ P(p, p)` as `(1 − γ) + γ · leave`: no cancellation when
        // the loop and the discount are within 1e-9 of 1.
        let leave: f64 = (edges[p].iter())
            .filter(|&&(q, _)| q != p)
            .map(|&(_, pr)| pr)
            .sum();
        row[p] = (1.0 - discount) + discount * leave;
        row[n] = rhs(p);
        for &(q, pr) in edges[p].iter().filter(|&&(q, _)| q != p) {
            row[q] -= discount * pr;
        }
    }
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        let pivot_row = a[col].clone();
        for (row, values) in a.iter_mut().enumerate() {
            if row != col && values[col] != 0.0 {
                let f = values[col] / pivot_row[col];
                for (value, pivot) in values[col..].iter_mut().zip(&pivot_row[col..]) {
                    *value -= f * pivot;
                }
            }
        }
    }
    (0..n).map(|p| a[p][n] / a[p][p]).collect()
}

impl RuleChain {
    fn behaviour(&self) -> BruteBehaviour {
        let n = self.edges.len();
        // Which states can reach Good at all: a plain fixpoint.
        let mut can = self.good.clone();
        loop {
            let mut changed = false;
            for p in 0..n {
                if !can[p] && self.edges[p].iter().any(|&(q, _)| can[q]) {
                    can[p] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        // And which can reach a state that cannot: elsewhere Good is sure.
        let mut doubtful: Vec<bool> = can.iter().map(|&c| !c).collect();
        loop {
            let mut changed = false;
            for p in 0..n {
                if !doubtful[p] && self.edges[p].iter().any(|&(q, _)| doubtful[q]) {
                    doubtful[p] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let reach = solve_pinned(
            &self.edges,
            1.0,
            &|p| match (can[p], doubtful[p]) {
                (false, _) => Some(0.0),
                (true, false) => Some(1.0),
                (true, true) => None,
            },
            &|_| 0.0,
        );
        // E[T · 1{Good}] = x + P E[T · 1{Good}] off Good and the hopeless.
        let weighted = solve_pinned(
            &self.edges,
            1.0,
            &|p| {
                if self.good[p] || !can[p] {
                    Some(0.0)
                } else {
                    None
                }
            },
            &|p| reach[p],
        );
        let steps = (reach[0] > 0.0).then(|| weighted[0] / reach[0]);
        BruteBehaviour {
            reach: reach[0],
            steps,
            route: self.route(),
        }
    }

    /// Every simple path from the start to Good, the most probable first
    /// (relative ties within 1e-9), then the shortest, then the first in
    /// state order. Most probable paths are simple: a cycle's probability
    /// is at most 1.
    fn route(&self) -> Vec<usize> {
        let mut best: Option<(f64, Vec<usize>)> = None;
        let mut path = vec![0usize];
        let mut on_path = vec![false; self.edges.len()];
        on_path[0] = true;
        self.extend_route(&mut path, &mut on_path, 1.0, &mut best);
        let Some((_, nodes)) = best else {
            return Vec::new();
        };
        let mut route: Vec<usize> = Vec::new();
        for v in nodes {
            if route.last() != Some(&self.base[v]) {
                route.push(self.base[v]);
            }
        }
        route
    }

    fn extend_route(
        &self,
        path: &mut Vec<usize>,
        on_path: &mut [bool],
        probability: f64,
        best: &mut Option<(f64, Vec<usize>)>,
    ) {
        let v = *path.last().unwrap();
        if self.good[v] {
            let better = match best {
                None => true,
                Some((p, nodes)) => {
                    let bases = |ns: &[usize]| ns.iter().map(|&u| self.base[u]).collect::<Vec<_>>();
                    if probability > *p * (1.0 + 1e-9) {
                        true
                    } else if probability < *p * (1.0 - 1e-9) {
                        false
                    } else if path.len() != nodes.len() {
                        path.len() < nodes.len()
                    } else {
                        bases(path) < bases(nodes)
                    }
                }
            };
            if better {
                *best = Some((probability, path.clone()));
            }
            return;
        }
        for &(q, pr) in &self.edges[v] {
            if on_path[q] {
                continue;
            }
            if let Some((p, _)) = best {
                if probability * pr < *p * (1.0 - 1e-9) {
                    continue;
                }
            }
            on_path[q] = true;
            path.push(q);
            self.extend_route(path, on_path, probability * pr, best);
            path.pop();
            on_path[q] = false;
        }
    }
}

/// The Markov chain a rule table induces from the start, over (state,
/// memory) pairs.
struct RuleChain {
    base: Vec<usize>,
    edges: Vec<Vec<(usize, f64)>>,
    good: Vec<bool>,
    reaches_bad: bool,
}

impl RuleChain {
    fn value(&self, discount: f64) -> f64 {
        let n = self.edges.len();
        chain_value(n, &|p| self.edges[p].clone(), &|p| self.good[p], discount)[0]
    }
}

fn rule_chain<M: Clone + Eq + std::hash::Hash>(
    model: &Tiny,
    empty: M,
    enter: &dyn Fn(&M, usize) -> M,
    complete: &dyn Fn(&M) -> bool,
    rule: &dyn Fn(usize, &M) -> Option<usize>,
) -> Option<RuleChain> {
    let start = (model.start, enter(&empty, model.start));
    let mut index: HashMap<(usize, M), usize> = HashMap::from([(start.clone(), 0)]);
    let mut states = vec![start];
    let mut edges: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut i = 0;
    while i < states.len() {
        let (s, m) = states[i].clone();
        i += 1;
        let mut out = Vec::new();
        if !model.goal[s] && !model.actions[s].is_empty() {
            let a = rule(s, &m)?;
            for &(t, pr) in &model.actions[s][a] {
                let q = (t, enter(&m, t));
                let qi = *index.entry(q.clone()).or_insert_with(|| {
                    states.push(q);
                    states.len() - 1
                });
                out.push((qi, pr));
            }
        }
        edges.push(out);
    }
    let good = states
        .iter()
        .map(|(s, m)| model.goal[*s] && complete(m))
        .collect();
    let reaches_bad = states.iter().any(|(s, m)| model.goal[*s] && !complete(m));
    Some(RuleChain {
        base: states.iter().map(|(s, _)| *s).collect(),
        edges,
        good,
        reaches_bad,
    })
}

/// The expected cost, final value and first choice of a strategy, by plain
/// recursion without memo. `achievable` answers for sets of candidate
/// indices; `value` gives the value of an achievable set.
pub struct BruteStrategy<'a> {
    pub n: usize,
    pub cost: Vec<f64>,
    pub prior: Vec<f64>,
    pub achievable: &'a dyn Fn(&[usize]) -> bool,
    pub value: &'a dyn Fn(&[usize]) -> f64,
    pub query_all: bool,
}

impl BruteStrategy<'_> {
    /// (Q, W, chosen candidate) at (K, N) as membership vectors.
    pub fn solve(&self, known: &[bool], denied: &[bool]) -> (f64, f64, Option<usize>) {
        let unknown: Vec<usize> = (0..self.n).filter(|&i| !known[i] && !denied[i]).collect();
        let k: Vec<usize> = (0..self.n).filter(|&i| known[i]).collect();
        let ku: Vec<usize> = (0..self.n).filter(|&i| !denied[i]).collect();
        if (self.achievable)(&ku) {
            return (0.0, (self.value)(&ku), None);
        }
        if !(self.achievable)(&k) {
            return (0.0, 0.0, None);
        }
        let mut options = Vec::new();
        for &q in &unknown {
            let mut yes = known.to_vec();
            yes[q] = true;
            let mut no = denied.to_vec();
            no[q] = true;
            let (qy, wy, _) = self.solve(&yes, denied);
            let (qn, wn, _) = self.solve(known, &no);
            let p = self.prior[q];
            options.push((
                q,
                self.cost[q] + p * qy + (1.0 - p) * qn,
                p * wy + (1.0 - p) * wn,
            ));
            if self.query_all {
                break;
            }
        }
        let min_cost = options.iter().map(|o| o.1).fold(f64::INFINITY, f64::min);
        let close: Vec<_> = options.iter().filter(|o| o.1 <= min_cost + 1e-9).collect();
        let max_value = close.iter().map(|o| o.2).fold(f64::NEG_INFINITY, f64::max);
        let pick = close.iter().find(|o| o.2 >= max_value - 1e-9).unwrap();
        (pick.1, pick.2, Some(pick.0))
    }
}

/// What a person said about one candidate, for [`BruteUnsure`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Said {
    Nothing,
    Yes,
    No,
    NotSure,
}

/// A finished state's policy set and its honour probability, or the
/// question asked: what [`BruteUnsure::solve`] gives besides `Q` and `W`.
#[derive(Debug, Clone, PartialEq)]
pub enum BruteStep {
    Achievable(Vec<usize>),
    Infeasible,
    LeftOut { kept: Vec<usize>, honour: f64 },
    Ask(usize),
}

/// The recursion over `(K, N, S)` with "not sure" at `rate`, from the
/// definitions: every unknown candidate is a question, every answer a
/// branch, every subset of the "not sure" ones a possible kept set.
pub struct BruteUnsure<'a> {
    pub n: usize,
    pub cost: Vec<f64>,
    pub prior: Vec<f64>,
    pub rate: f64,
    pub achievable: &'a dyn Fn(&[usize]) -> bool,
    pub value: &'a dyn Fn(&[usize]) -> f64,
    pub query_all: bool,
    pub memo: std::cell::RefCell<HashMap<Vec<Said>, (f64, f64, BruteStep)>>,
}

impl BruteUnsure<'_> {
    pub fn with(&self, said: &[Said], i: usize, what: Said) -> Vec<Said> {
        let mut next = said.to_vec();
        next[i] = what;
        next
    }

    /// `(Q, W, step)` at a state.
    pub fn solve(&self, said: &[Said]) -> (f64, f64, BruteStep) {
        if let Some(known) = self.memo.borrow().get(said) {
            return known.clone();
        }
        let solved = self.solve_fresh(said);
        self.memo.borrow_mut().insert(said.to_vec(), solved.clone());
        solved
    }

    fn solve_fresh(&self, said: &[Said]) -> (f64, f64, BruteStep) {
        let which = |w: &dyn Fn(Said) -> bool| -> Vec<usize> {
            (0..self.n).filter(|&i| w(said[i])).collect()
        };
        let not_denied = which(&|s| s != Said::No);
        let known = which(&|s| s == Said::Yes);
        let unsure = which(&|s| s == Said::NotSure);
        let unknown = which(&|s| s == Said::Nothing);
        if (self.achievable)(&not_denied) {
            return (
                0.0,
                (self.value)(&not_denied),
                BruteStep::Achievable(not_denied),
            );
        }
        if !(self.achievable)(&known) {
            return (0.0, 0.0, BruteStep::Infeasible);
        }
        if unknown.is_empty() {
            let (kept, honour) = self.kept(&known, &unsure);
            return (
                0.0,
                (self.value)(&kept) * honour,
                BruteStep::LeftOut { kept, honour },
            );
        }
        let mut options = Vec::new();
        for &q in &unknown {
            let p = self.prior[q];
            let (qy, wy, _) = self.solve(&self.with(said, q, Said::Yes));
            let (qn, wn, _) = self.solve(&self.with(said, q, Said::No));
            let (qs, ws, _) = self.solve(&self.with(said, q, Said::NotSure));
            let r = self.rate;
            options.push((
                q,
                self.cost[q] + (1.0 - r) * (p * qy + (1.0 - p) * qn) + r * qs,
                (1.0 - r) * (p * wy + (1.0 - p) * wn) + r * ws,
            ));
            if self.query_all {
                break;
            }
        }
        let min_cost = options.iter().map(|o| o.1).fold(f64::INFINITY, f64::min);
        let close: Vec<_> = options.iter().filter(|o| o.1 <= min_cost + 1e-9).collect();
        let max_value = close.iter().map(|o| o.2).fold(f64::NEG_INFINITY, f64::max);
        let pick = close.iter().find(|o| o.2 >= max_value - 1e-9).unwrap();
        // `Q` is the least cost; the tie-break may pick a question up to the
        // tie above it.
        (min_cost, pick.2, BruteStep::Ask(pick.0))
    }

    /// Of every achievable `K ∪ T`, `T ⊆ S`: the highest chance that nothing
    /// left out is wanted, then the higher value, then the first list.
    fn kept(&self, known: &[usize], unsure: &[usize]) -> (Vec<usize>, f64) {
        let mut sets = Vec::new();
        for mask in 0u64..(1 << unsure.len()) {
            let mut set: Vec<usize> = known.to_vec();
            set.extend(
                (0..unsure.len())
                    .filter(|&i| mask & (1 << i) != 0)
                    .map(|i| unsure[i]),
            );
            set.sort_unstable();
            if (self.achievable)(&set) {
                let honour: f64 = unsure
                    .iter()
                    .filter(|q| !set.contains(q))
                    .map(|&q| 1.0 - self.prior[q])
                    .product();
                sets.push((set, honour));
            }
        }
        let best = sets.iter().map(|s| s.1).fold(0.0, f64::max);
        let mut tied: Vec<_> = sets.into_iter().filter(|s| s.1 >= best - 1e-9).collect();
        tied.sort_by(|a, b| a.0.cmp(&b.0));
        let top = tied
            .iter()
            .map(|s| (self.value)(&s.0))
            .fold(f64::NEG_INFINITY, f64::max);
        tied.into_iter()
            .find(|s| (self.value)(&s.0) >= top - 1e-9)
            .unwrap()
    }
}

/// What the priced recursion does at a state: stop with the rule's step,
/// or ask.
#[derive(Debug, Clone, PartialEq)]
pub enum PricedStep {
    Stop(BruteStep),
    Ask(usize),
}

/// `(W, expected final value, expected cost, step)` at a state.
pub type PricedSolution = (f64, f64, f64, PricedStep);

/// The priced recursion `W` over `(K, N, S)` from the definitions: every
/// state, finished by the rule or not, every unknown candidate a question
/// and every answer a branch; `stop` the rule's final value where the rule
/// is finished (infeasible states included, at 0), none where it asks.
pub struct BrutePriced<'a> {
    pub rule: BruteUnsure<'a>,
    pub price: f64,
    pub memo: std::cell::RefCell<HashMap<Vec<Said>, PricedSolution>>,
}

impl BrutePriced<'_> {
    /// `(W, expected final value, expected cost, step)` at a state.
    pub fn solve(&self, said: &[Said]) -> PricedSolution {
        if let Some(known) = self.memo.borrow().get(said) {
            return known.clone();
        }
        let solved = self.solve_fresh(said);
        self.memo.borrow_mut().insert(said.to_vec(), solved.clone());
        solved
    }

    fn solve_fresh(&self, said: &[Said]) -> PricedSolution {
        let rule = &self.rule;
        let stop = match rule.solve(said) {
            (_, _, BruteStep::Ask(_)) => None,
            (_, value, step) => Some((value, step)),
        };
        let mut options = Vec::new();
        for q in (0..rule.n).filter(|&i| said[i] == Said::Nothing) {
            let (p, r) = (rule.prior[q], rule.rate);
            let (wy, vy, cy, _) = self.solve(&rule.with(said, q, Said::Yes));
            let (wn, vn, cn, _) = self.solve(&rule.with(said, q, Said::No));
            let (ws, vs, cs, _) = self.solve(&rule.with(said, q, Said::NotSure));
            let mix = |y: f64, n: f64, s: f64| (1.0 - r) * (p * y + (1.0 - p) * n) + r * s;
            options.push((
                q,
                -self.price * rule.cost[q] + mix(wy, wn, ws),
                mix(vy, vn, vs),
                rule.cost[q] + mix(cy, cn, cs),
            ));
        }
        let best = options
            .iter()
            .map(|o| o.1)
            .fold(f64::NEG_INFINITY, f64::max);
        // Within 1e-9, relative to the best where it is above 1 in size.
        let tie = 1e-9 * best.abs().max(1.0);
        if let Some((value, step)) = stop {
            if value >= best - tie {
                return (value, value, 0.0, PricedStep::Stop(step));
            }
        }
        let close: Vec<_> = options.iter().filter(|o| o.1 >= best - tie).collect();
        let top = close.iter().map(|o| o.2).fold(f64::NEG_INFINITY, f64::max);
        let pick = close.iter().find(|o| o.2 >= top - 1e-9).unwrap();
        (pick.1, pick.2, pick.3, PricedStep::Ask(pick.0))
    }
}
