//! The visiting order of an ordered policy (SPEC 3, "Values past the
//! budget"): a first guess by nearest neighbour on shortest-path distances
//! of the support graph, then improved by adjacent swaps measured on the
//! chain itself.

use super::mdp::Mdp;

/// No path.
const FAR: u32 = u32::MAX;

/// Breadth-first distances from `from` in the support graph `D(M)`.
/// O(V + E).
pub fn distances_from(mdp: &Mdp, from: u32) -> Vec<u32> {
    let mut distance = vec![FAR; mdp.num_states];
    distance[from as usize] = 0;
    let mut queue = std::collections::VecDeque::from([from]);
    while let Some(s) = queue.pop_front() {
        for a in mdp.actions(s) {
            for o in mdp.outcomes(a) {
                let t = mdp.outcome_target[o] as usize;
                if distance[t] == FAR {
                    distance[t] = distance[s as usize] + 1;
                    queue.push_back(t as u32);
                }
            }
        }
    }
    distance
}

/// The nearest-neighbour order of the members of `set` (candidate indices):
/// from the start, repeatedly the nearest remaining member from which every
/// other remaining one is still reachable (`reaches[i]`: the candidates
/// reachable from candidate `i`), ties to the first in state order.
/// `distance(from, to)` is the support-graph distance between states.
///
/// # Complexity
/// O(k²) distance look-ups for `k` members.
pub fn nearest_neighbour_order(
    start: u32,
    candidates: &[u32],
    reaches: &[u64],
    set: u64,
    distance: &mut dyn FnMut(u32, u32) -> u32,
) -> Vec<usize> {
    let mut order = Vec::new();
    let mut remaining = set;
    let mut at = start;
    while remaining != 0 {
        let mut best: Option<(bool, u32, usize)> = None;
        let mut rest = remaining;
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let others = remaining & !(1u64 << i);
            let keeps_all = others & !reaches[i] == 0;
            let d = distance(at, candidates[i]);
            // Members that keep the rest reachable first, then the nearest.
            let key = (!keeps_all, d, i);
            if best.is_none_or(|b| key < b) {
                best = Some(key);
            }
        }
        let (_, _, i) = best.expect("remaining is not empty");
        order.push(i);
        remaining &= !(1u64 << i);
        at = candidates[i];
    }
    order
}

/// The value of an order's chain, `None` where it is not achievable.
pub type Evaluate<'a, E> = dyn FnMut(&[usize]) -> Result<Option<f64>, E> + 'a;

/// Improves `order` by swapping neighbours while the value grows, at most
/// `passes` passes over it. `evaluate(order)` is the chain's value, `None`
/// where the chain is not achievable; swaps that the reachability masks
/// rule out are not evaluated. Returns the best order and its value.
pub fn improve_by_swaps<E>(
    mut order: Vec<usize>,
    mut value: f64,
    reaches: &[u64],
    passes: usize,
    evaluate: &mut Evaluate<'_, E>,
) -> Result<(Vec<usize>, f64), E> {
    for _ in 0..passes {
        let mut improved = false;
        for i in 0..order.len().saturating_sub(1) {
            let (a, b) = (order[i], order[i + 1]);
            // After the swap `a` comes after `b`: it must be reachable from it.
            if reaches[b] & (1u64 << a) == 0 {
                continue;
            }
            order.swap(i, i + 1);
            match evaluate(&order)? {
                Some(v) if v > value && !super::product::values_tie(v, value) => {
                    value = v;
                    improved = true;
                }
                _ => order.swap(i, i + 1),
            }
        }
        if !improved {
            break;
        }
    }
    Ok((order, value))
}
