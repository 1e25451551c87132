//! The visiting order of an ordered policy (SPEC 3, "Values past the
//! budget"): a short tour from the start through the members to a goal on
//! support-graph distances (nearest neighbour, then moves of one member and
//! reversals of a stretch while the tour gets shorter), or, where that
//! tour's chain is not achievable, the nearest-neighbour order that keeps
//! every remaining member reachable.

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

/// Support-graph distances among the start, the members of a set and the
/// goals, for tours through the members.
pub struct Distances {
    /// From the start to each member.
    pub from_start: Vec<u32>,
    /// `between[i][j]`: from member `i` to member `j`.
    pub between: Vec<Vec<u32>>,
    /// From each member to the nearest goal.
    pub to_goal: Vec<u32>,
}

impl Distances {
    /// The length of the walk start → `order` → goal; unreachable legs
    /// count as very long, so any walk that exists is shorter.
    fn length(&self, order: &[usize]) -> u64 {
        let leg = |d: u32| if d == FAR { 1u64 << 40 } else { u64::from(d) };
        let (Some(&first), Some(&last)) = (order.first(), order.last()) else {
            return 0;
        };
        let inner: u64 = order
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
                (d, j)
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
                if length < best {
                    (order, best, improved) = (moved, length, true);
                }
            }
        }
        for i in 0..k {
            for j in i + 2..=k {
                let mut reversed = order.clone();
                reversed[i..j].reverse();
                let length = distances.length(&reversed);
                if length < best {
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
