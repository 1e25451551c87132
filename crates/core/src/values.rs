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
use super::components::strongly_connected_components;
use super::dense::solve_dense;

/// Values are right to this, absolutely, for any discount.
pub const VALUE_ERROR: f64 = 1e-10;
/// Sweeps of one component before policy iteration takes over.
const SWEEPS_BEFORE_POLICY_ITERATION: usize = 256;
/// The largest component policy iteration solves (dense, O(n³) a round).
const DENSE_LIMIT: usize = 768;
/// Rounds of policy iteration before it gives up (it converges in a few).
const MAX_POLICY_ROUNDS: usize = 200;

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
    let graph = InnerGraph::new(model, inner, values.len());
    let mut clock = 0usize;
    for mut component in graph.components() {
        clock += component.len();
        if clock >= CLOCK_EVERY {
            clock = 0;
            check_deadline(deadline)?;
        }
        for p in component.iter_mut() {
            *p = inner[*p as usize];
        }
        component.sort_by_key(|&p| model.rank(p));
        solve_component(model, &component, values, deadline)?;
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
) -> Result<(), BudgetExceeded> {
    if let [p] = members {
        values[*p as usize] = best_value(model, *p, values);
        return Ok(());
    }
    let discount = model.discount();
    let error_per_delta = discount / (1.0 - discount);
    let mut swept = 0usize;
    for sweep in 1.. {
        let mut delta = 0.0f64;
        for &p in members {
            let new = best_value(model, p, values);
            delta = delta.max((new - values[p as usize]).abs());
            values[p as usize] = new;
        }
        if delta == 0.0 || delta * error_per_delta <= VALUE_ERROR {
            return Ok(());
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
    fn components(&self) -> Vec<Vec<u32>> {
        strongly_connected_components(&self.start, &self.targets)
    }
}
