//! Values of a discounted goal model by topological value iteration: the
//! strongly connected components of the allowed sub-model are solved one at
//! a time, successors first, so every component sees final values outside
//! itself. A component of one state is solved in closed form (its self-loop
//! divided out); a larger one by Gauss-Seidel sweeps in the order of the
//! progress ranking (states nearest `Good` first, so values flow outward in
//! one sweep), until the error bound `delta · γ / (1 − γ)` is below
//! [`VALUE_ERROR`], and by policy iteration with an exact linear solve where
//! sweeps converge too slowly (discounts near 1 with tiny probabilities).
//! One file: the three solves share the component order and the bound.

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
/// The smallest component whose sweeps run on a flat copy and skip the
/// members that cannot change: below it, copying it and finding them cost
/// more than sweeping it.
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
    if members.len() < STALE_TRACKING {
        return solve_small(model, members, values, deadline);
    }
    let discount = model.discount();
    let error_per_delta = discount / (1.0 - discount);
    // The sweeps read a copy of the component in its own flat arrays (see
    // [`Local`]) and write the values back once at the end.
    let mut local = Local::of(model, members, values, slot);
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
        for i in 0..members.len() {
            if let Some((stale, _)) = &mut stale {
                if !std::mem::replace(&mut stale[i], false) {
                    continue;
                }
            }
            let old = local.values[i];
            let new = local.best_value(i);
            local.values[i] = new;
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
            local.write_back(members, values);
            return Ok(());
        }
        if stale.is_none() {
            // What the first sweep changed after a member was updated
            // makes it stale for the second.
            let predecessors = local.predecessors();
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
            local.write_back(members, values);
            return policy_iteration(model, members, values, deadline);
        }
    }
    unreachable!("the loop above returns")
}

/// Plain sweeps of a small component on the model itself: copying it costs
/// more than the sweeps gain.
fn solve_small<M: ValueModel>(
    model: &M,
    members: &[u32],
    values: &mut [f64],
    deadline: Option<std::time::Instant>,
) -> Result<(), BudgetExceeded> {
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

/// One component as its sweeps read it: the members' values first, then
/// one slot per edge that leaves the component holding the (final) value
/// of its target, and each allowed action as its terms without the
/// self-loop and its denominator, precomputed. The update of a member does
/// the same floating-point operations in the same order as
/// [`best_value`] on the model, so the values are the same bit for bit;
/// only the indirections through the model's layout are gone.
struct Local {
    /// Members' values, then the values outside that the members read.
    values: Vec<f64>,
    /// Actions of member `i`: `act_start[i]..act_start[i + 1]`.
    act_start: Vec<u32>,
    /// Terms of action `a`: `term_start[a]..term_start[a + 1]`.
    term_start: Vec<u32>,
    /// `(1 − γ) + γ · leave` of each action.
    denominator: Vec<f64>,
    /// Whether an action's denominator differs from the one before it.
    /// A member's actions are grouped by denominator, so each group needs
    /// one division: correctly rounded division by the same positive number
    /// keeps the order, so the largest quotient is that of the largest
    /// numerator, bit for bit.
    new_denominator: Vec<bool>,
    /// Each term's slot in `values` and its probability.
    term_slot: Vec<u32>,
    term_prob: Vec<f64>,
    discount: f64,
    members: usize,
}

impl Local {
    /// `slot` maps a state to its place in `members` while this runs and
    /// is `u32::MAX` everywhere again after.
    fn of<M: ValueModel>(model: &M, members: &[u32], values: &[f64], slot: &mut [u32]) -> Local {
        for (i, &p) in members.iter().enumerate() {
            slot[p as usize] = i as u32;
        }
        let discount = model.discount();
        let mut local = Local {
            values: members.iter().map(|&p| values[p as usize]).collect(),
            act_start: Vec::with_capacity(members.len() + 1),
            term_start: vec![0],
            denominator: Vec::new(),
            new_denominator: Vec::new(),
            term_slot: Vec::new(),
            term_prob: Vec::new(),
            discount,
            members: members.len(),
        };
        local.act_start.push(0);
        // A member's actions as (denominator, range in `terms`), to be grouped.
        let mut actions: Vec<(f64, std::ops::Range<usize>)> = Vec::new();
        let mut terms: Vec<(u32, f64)> = Vec::new();
        for &p in members {
            actions.clear();
            terms.clear();
            for (successors, probs) in model.actions(p) {
                let mut leave = 0.0;
                let first = terms.len();
                for (&q, &prob) in successors.iter().zip(probs) {
                    if q == p {
                        continue;
                    }
                    leave += prob;
                    let at = match slot[q as usize] {
                        u32::MAX => {
                            local.values.push(values[q as usize]);
                            local.values.len() as u32 - 1
                        }
                        j => j,
                    };
                    terms.push((at, prob));
                }
                actions.push(((1.0 - discount) + discount * leave, first..terms.len()));
            }
            actions.sort_by_key(|(denominator, _)| denominator.to_bits());
            let mut previous: Option<u64> = None;
            for (denominator, range) in &actions {
                let bits = denominator.to_bits();
                local.new_denominator.push(previous != Some(bits));
                previous = Some(bits);
                local.denominator.push(*denominator);
                for &(at, prob) in &terms[range.clone()] {
                    local.term_slot.push(at);
                    local.term_prob.push(prob);
                }
                local.term_start.push(local.term_slot.len() as u32);
            }
            local.act_start.push(local.denominator.len() as u32);
        }
        for &p in members {
            slot[p as usize] = u32::MAX;
        }
        local
    }

    /// [`best_value`] of member `i` on the current values.
    #[inline]
    fn best_value(&self, i: usize) -> f64 {
        let actions = self.act_start[i] as usize..self.act_start[i + 1] as usize;
        let mut best = 0.0f64;
        // The largest numerator of the current group of denominators.
        let mut top = f64::NEG_INFINITY;
        for a in actions.clone() {
            let terms = self.term_start[a] as usize..self.term_start[a + 1] as usize;
            let mut rest = 0.0;
            for (&at, &prob) in self.term_slot[terms.clone()]
                .iter()
                .zip(&self.term_prob[terms])
            {
                rest += prob * self.values[at as usize];
            }
            if self.new_denominator[a] && a > actions.start {
                best = best.max(top / self.denominator[a - 1]);
                top = f64::NEG_INFINITY;
            }
            top = top.max(self.discount * rest);
        }
        if !actions.is_empty() {
            best = best.max(top / self.denominator[actions.end - 1]);
        }
        best
    }

    /// For each member, the members whose update reads its value (itself
    /// left out: its own loop is divided out of its update).
    fn predecessors(&self) -> Predecessors {
        let n = self.members;
        let mut start = vec![0u32; n + 1];
        for (j, _) in self.reads() {
            start[j + 1] += 1;
        }
        for j in 0..n {
            start[j + 1] += start[j];
        }
        let mut fill = start.clone();
        let mut sources = vec![0u32; start[n] as usize];
        for (j, i) in self.reads() {
            sources[fill[j] as usize] = i as u32;
            fill[j] += 1;
        }
        Predecessors { start, sources }
    }

    /// `(j, i)` for every term of member `i` that reads member `j`.
    fn reads(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.members).flat_map(move |i| {
            let first = self.term_start[self.act_start[i] as usize] as usize;
            let last = self.term_start[self.act_start[i + 1] as usize] as usize;
            self.term_slot[first..last]
                .iter()
                .filter(|&&at| (at as usize) < self.members)
                .map(move |&at| (at as usize, i))
        })
    }

    fn write_back(&self, members: &[u32], values: &mut [f64]) {
        for (i, &p) in members.iter().enumerate() {
            values[p as usize] = self.values[i];
        }
    }
}

/// For each member of a component (by its place in `members`), the members
/// whose update reads its value.
struct Predecessors {
    start: Vec<u32>,
    sources: Vec<u32>,
}

impl Predecessors {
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A random model: states `0..inner` solve, the two after them are
    /// absorbing with values 0 and 1.
    #[derive(Debug, Clone)]
    struct Random {
        discount: f64,
        rank: Vec<u32>,
        /// Per state, its actions as (successors, probabilities).
        actions: Vec<Vec<(Vec<u32>, Vec<f64>)>>,
    }

    impl ValueModel for Random {
        fn discount(&self) -> f64 {
            self.discount
        }
        fn rank(&self, p: u32) -> u32 {
            self.rank[p as usize]
        }
        fn actions(&self, p: u32) -> impl Iterator<Item = (&[u32], &[f64])> {
            self.actions[p as usize]
                .iter()
                .map(|(s, p)| (s.as_slice(), p.as_slice()))
        }
    }

    fn random_model() -> impl Strategy<Value = Random> {
        (2usize..150, 0usize..4).prop_flat_map(|(n, d)| {
            let discount = [0.5, 0.9, 0.95, 0.999][d];
            let outcome = (0..n as u32 + 2, 1u32..20);
            let action = proptest::collection::vec(outcome, 1..4);
            let state = proptest::collection::vec(action, 1..4);
            (
                proptest::collection::vec(state, n),
                proptest::collection::vec(0u32..8, n),
            )
                .prop_map(move |(states, rank)| Random {
                    discount,
                    rank,
                    actions: states
                        .into_iter()
                        .map(|actions| {
                            actions
                                .into_iter()
                                .map(|outcomes| {
                                    let total: u32 = outcomes.iter().map(|o| o.1).sum();
                                    outcomes
                                        .iter()
                                        .map(|&(q, w)| (q, w as f64 / total as f64))
                                        .unzip()
                                })
                                .collect()
                        })
                        .collect(),
                })
        })
    }

    /// The plain sweeps on the model itself: every member updated every
    /// sweep, the same stopping rule and the same fallback.
    fn reference(model: &Random, values: &mut [f64]) {
        let n = model.actions.len();
        let inner: Vec<u32> = (0..n as u32).collect();
        let components = InnerGraph::new(model, &inner, values.len()).components();
        for members in components.iter() {
            let mut members = members.to_vec();
            members.sort_by_key(|&p| model.rank(p));
            if let [p] = members[..] {
                values[p as usize] = best_value(model, p, values);
                continue;
            }
            let error_per_delta = model.discount / (1.0 - model.discount);
            for sweep in 1.. {
                let mut delta = 0.0f64;
                for &p in &members {
                    let new = best_value(model, p, values);
                    delta = delta.max((new - values[p as usize]).abs());
                    values[p as usize] = new;
                }
                if delta == 0.0 || delta * error_per_delta <= VALUE_ERROR {
                    break;
                }
                if sweep >= SWEEPS_BEFORE_POLICY_ITERATION && members.len() <= DENSE_LIMIT {
                    policy_iteration(model, &members, values, None).unwrap();
                    break;
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The component sweeps on their flat copies, with stale members
        /// skipped and divisions shared, give the plain sweeps' values bit
        /// for bit.
        #[test]
        fn sweeps_match_the_plain_ones_bit_for_bit(model in random_model()) {
            let n = model.actions.len();
            let mut expected = vec![0.0; n + 2];
            expected[n + 1] = 1.0;
            let mut got = expected.clone();
            reference(&model, &mut expected);
            let inner: Vec<u32> = (0..n as u32).collect();
            solve_components(&model, &inner, &mut got, None).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&got), bits(&expected));
        }
    }
}
