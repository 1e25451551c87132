//! The visiting order of an ordered policy (docs/method.md, "Ordered policies past the product
//! budget"): a short tour from the start through the members to a goal on
//! distances of the support graph weighted by `1 / p` per outcome, along
//! goal-free actions between members (nearest neighbour, then moves of one
//! member and reversals of a stretch while the tour gets shorter), and the
//! nearest-neighbour order that keeps every remaining member reachable.

use super::mdp::Mdp;
use super::sets::CandidateSet;

/// No path.
const FAR: f64 = f64::INFINITY;

/// Shortest distances from `from` in the support graph `D(M)` along the
/// actions that `usable` allows (all of them with `None`), an outcome of
/// probability `p` counting `1 / p`: the expected tries to take that step
/// if the others led nowhere, so a cell that a goal-free action leaves only
/// one time in twenty is twenty steps away from its neighbour. Dijkstra,
/// O(E log V).
pub fn distances_from(mdp: &Mdp, from: u32, usable: Option<&[bool]>) -> Vec<f64> {
    use std::cmp::Reverse;
    let mut distance = vec![FAR; mdp.num_states];
    distance[from as usize] = 0.0;
    let mut heap = std::collections::BinaryHeap::from([(Reverse(Ordered(0.0)), from)]);
    while let Some((Reverse(Ordered(d)), s)) = heap.pop() {
        if d > distance[s as usize] {
            continue;
        }
        for a in mdp.actions(s) {
            if usable.is_some_and(|usable| !usable[a]) {
                continue;
            }
            for o in mdp.outcomes(a) {
                let t = mdp.outcome_target[o] as usize;
                let through = d + 1.0 / mdp.outcome_prob[o];
                if through < distance[t] {
                    distance[t] = through;
                    heap.push((Reverse(Ordered(through)), t as u32));
                }
            }
        }
    }
    distance
}

/// A distance with a total order (never NaN here), for heaps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ordered(pub(crate) f64);

impl Eq for Ordered {}

impl PartialOrd for Ordered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ordered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// What a missing leg counts in a tour's length: more than any leg that
/// exists, and still finite when 64 of them are added up.
const UNREACHABLE_LEG: f64 = 1e300;

/// A leg between members: along goal-free actions where it can be (before
/// the last member an ordered policy may not risk a goal), else through
/// risky ones at a penalty that makes it longer than any goal-free leg.
pub fn leg(goal_free: f64, any: f64, penalty: f64) -> f64 {
    if goal_free.is_finite() {
        goal_free
    } else if any.is_finite() {
        (any + penalty).min(UNREACHABLE_LEG / 1e6)
    } else {
        FAR
    }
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
    reaches: &[CandidateSet],
    set: CandidateSet,
    distance: &mut dyn FnMut(u32, u32) -> f64,
) -> Vec<usize> {
    let mut order = Vec::new();
    let mut remaining = set;
    let mut at = start;
    while !remaining.is_empty() {
        let mut best: Option<(bool, f64, usize)> = None;
        for i in remaining {
            let keeps_all = remaining.without(i).is_subset(reaches[i]);
            let d = distance(at, candidates[i]);
            // Members that keep the rest reachable first, then the nearest.
            let key = (!keeps_all, d, i);
            if best.is_none_or(|b| (key.0, Ordered(key.1), key.2) < (b.0, Ordered(b.1), b.2)) {
                best = Some(key);
            }
        }
        let (_, _, i) = best.expect("remaining is not empty");
        order.push(i);
        remaining.remove(i);
        at = candidates[i];
    }
    order
}

/// Support-graph distances among the start, the members of a set and the
/// goals, for tours through the members.
pub struct Distances {
    /// From the start to each member.
    pub from_start: Vec<f64>,
    /// `between[i][j]`: from member `i` to member `j`.
    pub between: Vec<Vec<f64>>,
    /// From each member to the nearest goal.
    pub to_goal: Vec<f64>,
}

impl Distances {
    /// The length of the walk start → `order` → goal; unreachable legs
    /// count as very long, so any walk that exists is shorter.
    fn length(&self, order: &[usize]) -> f64 {
        // Above any leg that exists (risky legs are capped below it).
        let leg = |d: f64| if d.is_finite() { d } else { UNREACHABLE_LEG };
        let (Some(&first), Some(&last)) = (order.first(), order.last()) else {
            return 0.0;
        };
        let inner: f64 = order
            .windows(2)
            .map(|w| leg(self.between[w[0]][w[1]]))
            .sum();
        leg(self.from_start[first]) + inner + leg(self.to_goal[last])
    }
}

/// A short tour through every member (indices `0..k` into `distances`):
/// nearest neighbour from the start, then, while the tour gets shorter,
/// moving one member to another place and reversing stretches.
///
/// # Complexity
/// O(k³) per improving pass, at most `k` passes.
pub fn short_tour(distances: &Distances) -> Vec<usize> {
    let k = distances.from_start.len();
    let mut order = Vec::with_capacity(k);
    let mut used = vec![false; k];
    let mut at: Option<usize> = None;
    for _ in 0..k {
        let next = (0..k)
            .filter(|&j| !used[j])
            .min_by_key(|&j| {
                let d = match at {
                    None => distances.from_start[j],
                    Some(i) => distances.between[i][j],
                };
                (Ordered(d), j)
            })
            .expect("a member is left");
        used[next] = true;
        order.push(next);
        at = Some(next);
    }
    let mut best = distances.length(&order);
    for _ in 0..k {
        let mut improved = false;
        for from in 0..k {
            for to in 0..k {
                if from == to {
                    continue;
                }
                let mut moved = order.clone();
                let member = moved.remove(from);
                moved.insert(to, member);
                let length = distances.length(&moved);
                if length < best - 1e-9 {
                    (order, best, improved) = (moved, length, true);
                }
            }
        }
        for i in 0..k {
            for j in i + 2..=k {
                let mut reversed = order.clone();
                reversed[i..j].reverse();
                let length = distances.length(&reversed);
                if length < best - 1e-9 {
                    (order, best, improved) = (reversed, length, true);
                }
            }
        }
        if !improved {
            break;
        }
    }
    order
}
