//! Values of a discounted goal model by topological value iteration: the
//! strongly connected components of the allowed sub-model are solved one at
//! a time, successors first, so every component sees final values outside
//! itself. A component of one state is solved in closed form (its self-loop
//! divided out); a larger one by Gauss-Seidel sweeps in the order of the
//! progress ranking (states nearest `Good` first, so values flow outward in
//! one sweep), until the error bound `delta · γ / (1 − γ)` is below
//! [`VALUE_ERROR`], and by policy iteration with an exact linear solve where
//! sweeps converge too slowly (discounts near 1 with tiny probabilities).

use super::budget::{check_deadline, BudgetExceeded, CLOCK_EVERY};
use super::components::{strongly_connected_components, Components};
use super::dense::solve_dense;

/// Values are right to this, absolutely, for any discount.
pub const VALUE_ERROR: f64 = 1e-10;
/// Sweeps of one component before policy iteration takes over.
const SWEEPS_BEFORE_POLICY_ITERATION: usize = 256;
/// The largest component policy iteration solves (dense, O(n³) a round).
const DENSE_LIMIT: usize = 768;
/// Rounds of policy iteration before it gives up (it converges in a few).
const MAX_POLICY_ROUNDS: usize = 200;
/// The smallest component whose sweeps skip the members that cannot
/// change: below it, finding them costs more than sweeping them.
const STALE_TRACKING: usize = 64;

/// A discounted model over states `0..len()`, seen through its allowed
/// actions.
pub trait ValueModel {
    /// `γ`.
    fn discount(&self) -> f64;
    /// The progress rank of a state (lower is nearer `Good`).
    fn rank(&self, p: u32) -> u32;
    /// The allowed actions of `p`, as (successors, probabilities).
    fn actions(&self, p: u32) -> impl Iterator<Item = (&[u32], &[f64])>;
}

/// Solves `values` on `inner` (the non-absorbing states reachable along
/// allowed actions; every other state's value is already final in
/// `values`).
///
/// # Complexity
/// O(V_I + E_I) for the components, then per component O(sweeps · E_C),
/// one sweep where it is a single state; policy iteration costs O(n³) per
/// round on a component of `n` states.
pub fn solve_components<M: ValueModel>(
    model: &M,
    inner: &[u32],
    values: &mut [f64],
    deadline: Option<std::time::Instant>,
) -> Result<(), BudgetExceeded> {
    // The edges are needed only to find the components: freed before the
    // sweeps, which on a long chain are where memory peaks.
    let components = InnerGraph::new(model, inner, values.len()).components();
    let mut clock = 0usize;
    let mut slot = vec![u32::MAX; values.len()];
    let mut component = Vec::new();
    for members in components.iter() {
        clock += members.len();
        if clock >= CLOCK_EVERY {
            clock = 0;
            check_deadline(deadline)?;
        }
        component.clear();
        component.extend(members.iter().map(|&p| inner[p as usize]));
        component.sort_by_key(|&p| model.rank(p));
        solve_component(model, &component, values, deadline, &mut slot)?;
    }
    Ok(())
}

/// `γ · Σ_{q ≠ p} P(q) V(q) / (1 − γ P(p))`: the action's value with its
/// self-loop divided out, which has the same fixpoint as the plain Bellman
/// update and reaches it at once where the loop is the only cycle.
fn action_value(p: u32, successors: &[u32], probs: &[f64], values: &[f64], discount: f64) -> f64 {
    let (mut leave, mut rest) = (0.0, 0.0);
    for (&q, &prob) in successors.iter().zip(probs) {
        if q != p {
            leave += prob;
            rest += prob * values[q as usize];
        }
    }
    // `1 − γ·stay` written as `(1 − γ) + γ·leave`: no cancellation when
    // both the discount and the loop are near 1.
    discount * rest / ((1.0 - discount) + discount * leave)
}

fn best_value<M: ValueModel>(model: &M, p: u32, values: &[f64]) -> f64 {
    let discount = model.discount();
    model
        .actions(p)
        .map(|(succ, probs)| action_value(p, succ, probs, values, discount))
        .fold(0.0f64, f64::max)
}

fn solve_component<M: ValueModel>(
    model: &M,
    members: &[u32],
    values: &mut [f64],
    deadline: Option<std::time::Instant>,
    slot: &mut [u32],
) -> Result<(), BudgetExceeded> {
    if let [p] = members {
        values[*p as usize] = best_value(model, *p, values);
        return Ok(());
    }
    let discount = model.discount();
    let error_per_delta = discount / (1.0 - discount);
    let mut swept = 0usize;
    // In a large component, after the first sweep only the members with a
    // successor that changed since they were last updated are updated
    // again: the others would get the same value, bit for bit, so the
    // sweeps are exactly the plain ones while doing only the work where
    // values still move (a long chain converges near the goal, and far from
    // it underflows to rest at once).
    let mut changed = vec![false; members.len()];
    let mut stale: Option<(Vec<bool>, Predecessors)> = None;
    for sweep in 1.. {
        let mut delta = 0.0f64;
        for (i, &p) in members.iter().enumerate() {
            if let Some((stale, _)) = &mut stale {
                if !std::mem::replace(&mut stale[i], false) {
                    continue;
                }
            }
            let old = values[p as usize];
            let new = best_value(model, p, values);
            values[p as usize] = new;
            if new.to_bits() == old.to_bits() {
                continue;
            }
            delta = delta.max((new - old).abs());
            match &mut stale {
                Some((stale, predecessors)) => {
                    for &j in predecessors.of(i) {
                        stale[j as usize] = true;
                    }
                }
                None => changed[i] = true,
            }
        }
        if delta == 0.0 || delta * error_per_delta <= VALUE_ERROR {
            return Ok(());
        }
        if stale.is_none() && members.len() >= STALE_TRACKING {
            // What the first sweep changed after a member was updated
            // makes it stale for the second.
            let predecessors = Predecessors::within(model, members, slot);
            let mut first = vec![false; members.len()];
            for (j, _) in changed.iter().enumerate().filter(|(_, &c)| c) {
                for &i in predecessors.of(j) {
                    if (i as usize) < j {
                        first[i as usize] = true;
                    }
                }
            }
            stale = Some((first, predecessors));
        }
        swept += members.len();
        if swept >= CLOCK_EVERY {
            swept = 0;
            check_deadline(deadline)?;
        }
        if sweep >= SWEEPS_BEFORE_POLICY_ITERATION && members.len() <= DENSE_LIMIT {
            return policy_iteration(model, members, values, deadline);
        }
    }
    unreachable!("the loop above returns")
}

/// For each member of a component (by its place in `members`), the members
/// whose update reads its value: those with an allowed action into it,
/// itself left out (its own loop is divided out of its update).
struct Predecessors {
    start: Vec<u32>,
    sources: Vec<u32>,
}

impl Predecessors {
    /// `slot` maps a state to its place in `members` while this runs and
    /// is `u32::MAX` everywhere again after.
    fn within<M: ValueModel>(model: &M, members: &[u32], slot: &mut [u32]) -> Predecessors {
        for (i, &p) in members.iter().enumerate() {
            slot[p as usize] = i as u32;
        }
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for (i, &p) in members.iter().enumerate() {
            for (succ, _) in model.actions(p) {
                for &q in succ {
                    let j = slot[q as usize];
                    if j != u32::MAX && q != p {
                        edges.push((j, i as u32));
                    }
                }
            }
        }
        for &p in members {
            slot[p as usize] = u32::MAX;
        }
        let mut start = vec![0u32; members.len() + 1];
        for &(j, _) in &edges {
            start[j as usize + 1] += 1;
        }
        for j in 0..members.len() {
            start[j + 1] += start[j];
        }
        let mut fill = start.clone();
        let mut sources = vec![0u32; edges.len()];
        for &(j, i) in &edges {
            sources[fill[j as usize] as usize] = i;
            fill[j as usize] += 1;
        }
        Predecessors { start, sources }
    }

    fn of(&self, j: usize) -> &[u32] {
        &self.sources[self.start[j] as usize..self.start[j + 1] as usize]
    }
}

/// Policy iteration on one component from the current values: evaluate the
/// greedy policy exactly (a dense linear solve), improve it where another
/// action is strictly better, until nothing changes.
fn policy_iteration<M: ValueModel>(
    model: &M,
    members: &[u32],
    values: &mut [f64],
    deadline: Option<std::time::Instant>,
) -> Result<(), BudgetExceeded> {
    let n = members.len();
    let discount = model.discount();
    let index: rustc_hash::FxHashMap<u32, usize> =
        members.iter().enumerate().map(|(i, &m)| (m, i)).collect();
    let local = |q: u32| index.get(&q).copied();
    let mut policy: Vec<usize> = members
        .iter()
        .map(|&p| greedy_action(model, p, values, None))
        .collect();
    for _ in 0..MAX_POLICY_ROUNDS {
        check_deadline(deadline)?;
        // (I − γ P_π) V = γ P_π V_outside, over the members.
        let mut matrix = vec![0.0f64; n * n];
        let mut rhs = vec![0.0f64; n];
        for (i, &p) in members.iter().enumerate() {
            matrix[i * n + i] = 1.0;
            let (succ, probs) = model.actions(p).nth(policy[i]).expect("a chosen action");
            for (&q, &prob) in succ.iter().zip(probs) {
                match local(q) {
                    Some(j) => matrix[i * n + j] -= discount * prob,
                    None => rhs[i] += discount * prob * values[q as usize],
                }
            }
        }
        let solution = solve_dense(&mut matrix, &mut rhs, n);
        for (i, &p) in members.iter().enumerate() {
            values[p as usize] = solution[i].clamp(0.0, 1.0);
        }
        let mut changed = false;
        for (i, &p) in members.iter().enumerate() {
            let better = greedy_action(model, p, values, Some(policy[i]));
            if better != policy[i] {
                policy[i] = better;
                changed = true;
            }
        }
        if !changed {
            return Ok(());
        }
    }
    Ok(())
}

/// The index (among allowed actions) of the best action on `values`; with
/// `current`, it is kept unless another is better by more than rounding.
fn greedy_action<M: ValueModel>(
    model: &M,
    p: u32,
    values: &[f64],
    current: Option<usize>,
) -> usize {
    let discount = model.discount();
    let scored: Vec<f64> = model
        .actions(p)
        .map(|(succ, probs)| action_value(p, succ, probs, values, discount))
        .collect();
    let (mut best, mut best_value) = (0usize, f64::NEG_INFINITY);
    for (k, &v) in scored.iter().enumerate() {
        if v > best_value {
            (best, best_value) = (k, v);
        }
    }
    match current {
        Some(c) if scored[c] >= best_value - 1e-15 * best_value.max(1e-300) => c,
        _ => best,
    }
}

/// The inner states and the edges between them along allowed actions, in
/// local indices.
struct InnerGraph {
    start: Vec<u32>,
    targets: Vec<u32>,
}

impl InnerGraph {
    fn new<M: ValueModel>(model: &M, inner: &[u32], num_states: usize) -> InnerGraph {
        let mut local = vec![u32::MAX; num_states];
        for (i, &p) in inner.iter().enumerate() {
            local[p as usize] = i as u32;
        }
        let mut start = Vec::with_capacity(inner.len() + 1);
        start.push(0u32);
        let mut targets = Vec::new();
        for &p in inner {
            for (succ, _) in model.actions(p) {
                for &q in succ {
                    let j = local[q as usize];
                    if j != u32::MAX {
                        targets.push(j);
                    }
                }
            }
            start.push(targets.len() as u32);
        }
        InnerGraph { start, targets }
    }

    /// Strongly connected components in reverse topological order.
    fn components(&self) -> Components {
        strongly_connected_components(&self.start, &self.targets)
    }
}
