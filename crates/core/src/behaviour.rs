//! How a policy behaves, in terms a person reads: on the policy's own Markov
//! chain (the one [`crate::policy_check`] checks), the probability that it
//! enters `Good`, the expected number of steps given that it does, and its
//! most probable route from the start to `Good`.
//!
//! Reach probabilities are solved qualitatively first (states that cannot
//! reach `Good` have 0, states from which nothing but `Good` can be reached
//! have exactly 1), and the rest by a linear solve, one strongly connected
//! component at a time, successors first. The expected steps come from the
//! same solve on `E[T · 1{Good}]`, divided by the reach probability.

use super::components::strongly_connected_components;
use super::dense::{solve_banded, solve_dense, Band};
use super::mdp::Mdp;
use super::ordering::Ordered;
use super::policy_check::ChainIndex;
use super::product::{Memory, Rule};

/// What a person reads about a policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Behaviour {
    /// The probability that the policy enters `Good` from the start.
    pub reach_probability: f64,
    /// The expected number of steps to `Good`, given that it is entered;
    /// `None` when it never is.
    pub expected_steps: Option<f64>,
    /// The base states of the most probable path from the start to `Good`
    /// (the product of its transition probabilities maximised; ties to the
    /// fewer steps, then to the first sequence in state order), each
    /// consecutive repeat once; empty when `Good` is unreachable.
    pub route: Vec<u32>,
}

/// Two path costs (sums of `−ln p`) within this are one probability.
const COST_TIE: f64 = 1e-9;
/// The largest component solved by dense elimination; larger ones by band
/// elimination where they are narrow, else by sweeps.
const DENSE_LIMIT: usize = 512;
/// Sweeps stop once no value moves by more than this.
const SWEEP_CONVERGED: f64 = 1e-15;
/// Work (edge visits) a swept component may take before it stops.
const SWEEP_WORK: usize = 400_000_000;
/// The most work (multiply-adds) a band solve may take; wider components
/// are swept.
const BAND_WORK: usize = SWEEP_WORK;
/// The most entries a band solve may hold (8 bytes each).
const BAND_ENTRIES: usize = 1 << 24;

/// What a chain state is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Node {
    /// A goal entered with every subgoal visited (in order).
    Good,
    /// Absorbing and not `Good`: a goal entered too early, a dead end, or a
    /// state without a rule.
    Stop,
    /// Moves on along its rule's action.
    Moves,
}

/// The policy's Markov chain over (state, memory) pairs reached from the
/// start, edges in CSR form.
struct Chain {
    base: Vec<u32>,
    node: Vec<Node>,
    edge_start: Vec<u32>,
    edge_target: Vec<u32>,
    edge_prob: Vec<f64>,
}

impl Chain {
    fn edges(&self, v: usize) -> std::ops::Range<usize> {
        self.edge_start[v] as usize..self.edge_start[v + 1] as usize
    }

    fn len(&self) -> usize {
        self.base.len()
    }

    /// Reverse edges in CSR form: `(start, sources)`.
    fn reverse(&self) -> (Vec<u32>, Vec<u32>) {
        let n = self.len();
        let mut count = vec![0u32; n + 1];
        for &t in &self.edge_target {
            count[t as usize + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut sources = vec![0u32; self.edge_target.len()];
        for v in 0..n {
            for e in self.edges(v) {
                let t = self.edge_target[e] as usize;
                sources[fill[t] as usize] = v as u32;
                fill[t] += 1;
            }
        }
        (count, sources)
    }
}

/// The behaviour of `rules` for the candidate set `set` (a mask over
/// `bit_of_state`), with `order` for an ordered policy (its memory is the
/// progress along `order`, as in [`crate::policy_check::check_policy`]).
/// `rules` are sorted by (state, memory).
///
/// # Complexity
/// O(C log C) for the chain's `C` states and edges, plus the linear solve:
/// O(n³) for a component of `n ≤ 512` states, O(n · l · u) for a larger one
/// of band widths `l` and `u` in its order, sweeps where that is too much.
pub fn behaviour(
    mdp: &Mdp,
    bit_of_state: &[u64],
    set: u64,
    order: Option<&[u32]>,
    rules: &[Rule],
) -> Behaviour {
    let chain = build_chain(mdp, bit_of_state, set, order, rules);
    let (rev_start, rev_source) = chain.reverse();
    let to_good = distances_to(&chain, &rev_start, &rev_source, |v| {
        chain.node[v] == Node::Good
    });
    if to_good[0] == u32::MAX {
        return Behaviour {
            reach_probability: 0.0,
            expected_steps: None,
            route: Vec::new(),
        };
    }
    let to_failure = distances_to(&chain, &rev_start, &rev_source, |v| to_good[v] == u32::MAX);
    let n = chain.len();
    // Reach probabilities: 1 where no failure is reachable, 0 where Good is
    // not, solved in between.
    let mut reach = vec![0.0f64; n];
    let mut open = vec![false; n];
    for v in 0..n {
        if to_good[v] != u32::MAX {
            if to_failure[v] == u32::MAX {
                reach[v] = 1.0;
            } else {
                open[v] = true;
            }
        }
    }
    let known: Vec<f64> = (0..n)
        .map(|v| {
            chain
                .edges(v)
                .filter(|&e| !open[chain.edge_target[e] as usize])
                .map(|e| chain.edge_prob[e] * reach[chain.edge_target[e] as usize])
                .sum()
        })
        .collect();
    solve_transient(&chain, &open, &known, &to_good, &mut reach);
    // E[T · 1{Good}] satisfies y = x + P y on the moving states with x > 0.
    let mut weighted_steps = vec![0.0f64; n];
    let moving: Vec<bool> = (0..n)
        .map(|v| chain.node[v] == Node::Moves && reach[v] > 0.0)
        .collect();
    solve_transient(&chain, &moving, &reach, &to_good, &mut weighted_steps);
    let reach_probability = reach[0].clamp(0.0, 1.0);
    Behaviour {
        reach_probability,
        expected_steps: (reach_probability > 0.0).then(|| weighted_steps[0] / reach_probability),
        route: most_probable_route(&chain),
    }
}

fn build_chain(
    mdp: &Mdp,
    bit_of_state: &[u64],
    set: u64,
    order: Option<&[u32]>,
    rules: &[Rule],
) -> Chain {
    let enter = |m: u64, t: u32| match order {
        None => m | (bit_of_state[t as usize] & set),
        Some(order) if order.get(m as usize) == Some(&t) => m + 1,
        Some(_) => m,
    };
    let complete = |m: u64| match order {
        None => m == set,
        Some(order) => m as usize == order.len(),
    };
    let start = (mdp.start, enter(0, mdp.start));
    let mut table = ChainIndex::new(mdp.num_states, order, rules.len());
    for (k, r) in rules.iter().enumerate() {
        // A rule of the other kind of memory is never looked up.
        let m = match (r.memory, order) {
            (Memory::Visited(visited), None) => visited.bits(),
            (Memory::Progress(i), Some(_)) => u64::from(i),
            _ => continue,
        };
        table.insert((r.state, m), k as u32);
    }
    let mut index = ChainIndex::new(mdp.num_states, order, rules.len());
    index.get_or_insert(start, 0);
    let mut states = vec![start];
    let mut chain = Chain {
        base: Vec::new(),
        node: Vec::new(),
        edge_start: vec![0],
        edge_target: Vec::new(),
        edge_prob: Vec::new(),
    };
    let mut next = 0;
    while next < states.len() {
        let (s, m) = states[next];
        next += 1;
        chain.base.push(s);
        let rule = table.get((s, m)).map(|k| rules[k as usize].action as usize);
        let node = match rule {
            _ if mdp.is_goal[s as usize] => {
                if complete(m) {
                    Node::Good
                } else {
                    Node::Stop
                }
            }
            Some(action) if mdp.actions(s).contains(&action) => {
                for o in mdp.outcomes(action) {
                    let t = mdp.outcome_target[o];
                    let q = (t, enter(m, t));
                    let fresh = states.len() as u32;
                    let target = index.get_or_insert(q, fresh);
                    if target == fresh {
                        states.push(q);
                    }
                    chain.edge_target.push(target);
                    chain.edge_prob.push(mdp.outcome_prob[o]);
                }
                Node::Moves
            }
            _ => Node::Stop,
        };
        chain.node.push(node);
        chain.edge_start.push(chain.edge_target.len() as u32);
    }
    chain
}

/// Steps from each chain state to the nearest state where `target` holds
/// (`u32::MAX`: none is reachable), by a backward search.
fn distances_to(
    chain: &Chain,
    rev_start: &[u32],
    rev_source: &[u32],
    target: impl Fn(usize) -> bool,
) -> Vec<u32> {
    let mut distance = vec![u32::MAX; chain.len()];
    let mut queue = std::collections::VecDeque::new();
    for (v, d) in distance.iter_mut().enumerate() {
        if target(v) {
            *d = 0;
            queue.push_back(v);
        }
    }
    while let Some(v) = queue.pop_front() {
        for &u in &rev_source[rev_start[v] as usize..rev_start[v + 1] as usize] {
            if distance[u as usize] == u32::MAX {
                distance[u as usize] = distance[v] + 1;
                queue.push_back(u as usize);
            }
        }
    }
    distance
}

/// Solves `z(v) = constant(v) + Σ_{w open} P(v, w) z(w)` for the `open`
/// states, whose every component can leave itself (so the system is
/// regular), writing `z` for them; other entries are left as they are.
fn solve_transient(chain: &Chain, open: &[bool], constant: &[f64], to_good: &[u32], z: &mut [f64]) {
    let inner: Vec<u32> = (0..chain.len() as u32)
        .filter(|&v| open[v as usize])
        .collect();
    if inner.is_empty() {
        return;
    }
    let mut local = vec![u32::MAX; chain.len()];
    for (i, &v) in inner.iter().enumerate() {
        local[v as usize] = i as u32;
    }
    let mut start = Vec::with_capacity(inner.len() + 1);
    start.push(0u32);
    let mut targets = Vec::new();
    for &v in &inner {
        for e in chain.edges(v as usize) {
            let j = local[chain.edge_target[e] as usize];
            if j != u32::MAX {
                targets.push(j);
            }
        }
        start.push(targets.len() as u32);
    }
    let mut solved = vec![false; chain.len()];
    let mut slot = vec![u32::MAX; chain.len()];
    let mut component = Vec::new();
    for members in strongly_connected_components(&start, &targets).iter() {
        component.clear();
        component.extend(members.iter().map(|&v| inner[v as usize]));
        // Nearest to Good first, so values flow outward within a sweep.
        component.sort_by_key(|&v| (to_good[v as usize], v));
        solve_chain_component(chain, &component, constant, &solved, &mut slot, z);
        for &v in &component {
            solved[v as usize] = true;
        }
    }
}

/// One component, every state it leads to outside it already in `z`.
fn solve_chain_component(
    chain: &Chain,
    component: &[u32],
    constant: &[f64],
    solved: &[bool],
    slot: &mut [u32],
    z: &mut [f64],
) {
    let size = component.len();
    // Per member: the constant plus what solved states contribute, and the
    // probability of leaving the member (not `1 − loop`: no cancellation
    // when the loop is near 1).
    let mut rhs = vec![0.0f64; size];
    let mut leave = vec![0.0f64; size];
    for (i, &v) in component.iter().enumerate() {
        rhs[i] = constant[v as usize];
        for e in chain.edges(v as usize) {
            let t = chain.edge_target[e];
            let p = chain.edge_prob[e];
            if t != v {
                leave[i] += p;
            }
            if solved[t as usize] {
                rhs[i] += p * z[t as usize];
            }
        }
    }
    if size == 1 {
        z[component[0] as usize] = rhs[0] / leave[0];
        return;
    }
    // The edges within the component, in local indices (`slot` maps a
    // chain state to its place in the component, and is cleared after).
    for (i, &v) in component.iter().enumerate() {
        slot[v as usize] = i as u32;
    }
    let mut within_start = Vec::with_capacity(size + 1);
    within_start.push(0usize);
    let mut within: Vec<(usize, f64)> = Vec::new();
    for &v in component {
        for e in chain.edges(v as usize) {
            let t = chain.edge_target[e];
            let j = slot[t as usize];
            if t != v && j != u32::MAX {
                within.push((j as usize, chain.edge_prob[e]));
            }
        }
        within_start.push(within.len());
    }
    for &v in component {
        slot[v as usize] = u32::MAX;
    }
    let edges_of = |i: usize| &within[within_start[i]..within_start[i + 1]];
    let x = if size <= DENSE_LIMIT {
        let mut matrix = vec![0.0f64; size * size];
        for i in 0..size {
            matrix[i * size + i] = leave[i];
            for &(j, p) in edges_of(i) {
                matrix[i * size + j] -= p;
            }
        }
        solve_dense(&mut matrix, &mut rhs, size)
    } else if let Some((lower, upper)) = narrow_band(size, &within, &within_start) {
        // Long chains (corridors) are narrow in the order nearest to Good
        // first: an exact solve in time linear in their length, where
        // sweeps would need a number of rounds that grows with it.
        let mut band = Band::zeros(size, lower, upper);
        for (i, &leave) in leave.iter().enumerate() {
            *band.at(i, i) = leave;
            for &(j, p) in edges_of(i) {
                *band.at(i, j) -= p;
            }
        }
        solve_banded(&mut band, &mut rhs)
    } else {
        let sweeps = (SWEEP_WORK / within.len().max(1)).max(1000);
        let mut x = vec![0.0f64; size];
        for _ in 0..sweeps {
            let mut moved = 0.0f64;
            for i in 0..size {
                let sum: f64 = rhs[i] + edges_of(i).iter().map(|&(j, p)| p * x[j]).sum::<f64>();
                let value = sum / leave[i];
                moved = moved.max((value - x[i]).abs() / value.abs().max(1.0));
                x[i] = value;
            }
            if moved <= SWEEP_CONVERGED {
                break;
            }
        }
        x
    };
    for (i, &v) in component.iter().enumerate() {
        z[v as usize] = x[i];
    }
}

/// The widths below and above the diagonal of a component's matrix in its
/// order, where a band solve of them fits [`BAND_WORK`] and
/// [`BAND_ENTRIES`].
fn narrow_band(
    size: usize,
    within: &[(usize, f64)],
    within_start: &[usize],
) -> Option<(usize, usize)> {
    let (mut lower, mut upper) = (0usize, 0usize);
    for i in 0..size {
        for &(j, _) in &within[within_start[i]..within_start[i + 1]] {
            if j < i {
                lower = lower.max(i - j);
            } else {
                upper = upper.max(j - i);
            }
        }
    }
    let work = size.saturating_mul((lower + 1).saturating_mul(upper + 1));
    let entries = size.saturating_mul(lower + upper + 1);
    (work <= BAND_WORK && entries <= BAND_ENTRIES).then_some((lower, upper))
}

/// The most probable path from the start to a `Good` state: the least sum
/// of `−ln p` (within [`COST_TIE`]), then the fewest steps, then the first
/// sequence of states in state order.
fn most_probable_route(chain: &Chain) -> Vec<u32> {
    let n = chain.len();
    let cost = |e: usize| -chain.edge_prob[e].ln();
    // Least costs from the start (Dijkstra; costs are ≥ 0).
    let mut best = vec![f64::INFINITY; n];
    best[0] = 0.0;
    let mut heap = std::collections::BinaryHeap::new();
    heap.push(std::cmp::Reverse((Ordered(0.0), 0u32)));
    while let Some(std::cmp::Reverse((Ordered(d), v))) = heap.pop() {
        if d > best[v as usize] {
            continue;
        }
        for e in chain.edges(v as usize) {
            let t = chain.edge_target[e] as usize;
            let through = d + cost(e);
            if through < best[t] {
                best[t] = through;
                heap.push(std::cmp::Reverse((Ordered(through), t as u32)));
            }
        }
    }
    let goods = (0..n).filter(|&v| chain.node[v] == Node::Good && best[v].is_finite());
    let Some(least) = goods.clone().map(|v| best[v]).min_by(f64::total_cmp) else {
        return Vec::new();
    };
    let ties = |a: f64, b: f64| a <= b + COST_TIE + 1e-12 * b.abs();
    let tight = |v: usize, e: usize| ties(best[v] + cost(e), best[chain.edge_target[e] as usize]);
    // Fewest steps along tight edges (every edge of a most probable path is
    // tight).
    let mut steps = vec![u32::MAX; n];
    steps[0] = 0;
    let mut queue = std::collections::VecDeque::from([0usize]);
    while let Some(v) = queue.pop_front() {
        for e in chain.edges(v) {
            let t = chain.edge_target[e] as usize;
            if steps[t] == u32::MAX && tight(v, e) {
                steps[t] = steps[v] + 1;
                queue.push_back(t);
            }
        }
    }
    let Some(fewest) = goods
        .clone()
        .filter(|&v| ties(best[v], least))
        .map(|v| steps[v])
        .min()
    else {
        return Vec::new();
    };
    // States from which an end (a tied Good at `fewest` steps) is reached
    // along tight edges that each add one step.
    let level = |v: usize, e: usize| {
        let t = chain.edge_target[e] as usize;
        tight(v, e) && steps[v] != u32::MAX && steps[t] == steps[v] + 1
    };
    let mut leads = vec![false; n];
    for v in goods.filter(|&v| ties(best[v], least) && steps[v] == fewest) {
        leads[v] = true;
    }
    let mut by_steps: Vec<usize> = (0..n).filter(|&v| steps[v] < fewest).collect();
    by_steps.sort_by_key(|&v| std::cmp::Reverse(steps[v]));
    for v in by_steps {
        leads[v] = chain
            .edges(v)
            .any(|e| level(v, e) && leads[chain.edge_target[e] as usize]);
    }
    // Walk forward, every state of the frontier sharing the route so far,
    // taking the first state in state order at each step.
    let mut frontier = vec![0usize];
    let mut route = vec![chain.base[0]];
    for _ in 0..fewest {
        let mut next: Vec<usize> = frontier
            .iter()
            .flat_map(|&v| {
                chain
                    .edges(v)
                    .filter(move |&e| level(v, e))
                    .map(|e| chain.edge_target[e] as usize)
            })
            .filter(|&t| leads[t])
            .collect();
        let Some(first) = next.iter().map(|&t| chain.base[t]).min() else {
            return Vec::new();
        };
        next.retain(|&t| chain.base[t] == first);
        next.sort_unstable();
        next.dedup();
        frontier = next;
        if route.last() != Some(&first) {
            route.push(first);
        }
    }
    route
}
