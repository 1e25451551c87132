//! Bottlenecks (docs/method.md): the dominators of a virtual sink that every goal
//! points to, on the support graph `D(M)`, one pass per distinct
//! determinized model.
//!
//! Every dominator of the sink lies on every path from the start to it, so
//! one path found by breadth-first search and one sweep along it find them
//! all: a path state is a dominator iff nothing reachable from the states
//! before it, without walking the path, lands past it. The pass reads the
//! model's CSR arrays directly and reuses its buffers across models.

use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

use rustc_hash::FxHashMap;

use super::mdp::Mdp;

/// Not visited, in the search's parents; off the path and not yet seen, in
/// the sweep's marks.
const UNSEEN: u32 = u32::MAX;
/// Off the path and already explored, in the sweep's marks.
const EXPLORED: u32 = u32::MAX - 1;

/// Below this much work (distinct models × (states + outcomes)) one thread
/// is faster than starting more.
const PARALLEL_WORK: usize = 1 << 18;

/// The support of state `s`: the targets of all its outcomes, which are
/// contiguous in the CSR table. O(1).
#[inline]
fn targets(mdp: &Mdp, s: u32) -> &[u32] {
    let actions = mdp.actions(s);
    let first = mdp.outcome_start[actions.start] as usize;
    let last = mdp.outcome_start[actions.end] as usize;
    &mdp.outcome_target[first..last]
}

/// The buffers of the bottleneck pass, sized to the states plus the sink
/// once and reused for every model.
#[derive(Default)]
struct Pass {
    /// Breadth-first parents; `UNSEEN` where not reached.
    parent: Vec<u32>,
    queue: Vec<u32>,
    /// A path state's index on the path, or `UNSEEN` / `EXPLORED`.
    mark: Vec<u32>,
    path: Vec<u32>,
    stack: Vec<u32>,
}

impl Pass {
    /// The sink's dominators other than itself, in state order, or `None`
    /// when no goal is reachable. O(V + E).
    fn bottlenecks(&mut self, mdp: &Mdp) -> Option<Vec<u32>> {
        let n = mdp.num_states;
        let start = mdp.start;
        self.parent.clear();
        self.parent.resize(n, UNSEEN);
        self.queue.clear();
        self.parent[start as usize] = start;
        self.queue.push(start);
        let mut head = 0;
        let mut goal = None;
        while let Some(&s) = self.queue.get(head) {
            head += 1;
            if mdp.is_goal[s as usize] {
                goal = Some(s);
                break;
            }
            for &t in targets(mdp, s) {
                if self.parent[t as usize] == UNSEEN {
                    self.parent[t as usize] = s;
                    self.queue.push(t);
                }
            }
        }
        let goal = goal?;

        // The path start ..= goal, then the sink.
        self.path.clear();
        let mut s = goal;
        self.path.push(s);
        while s != start {
            s = self.parent[s as usize];
            self.path.push(s);
        }
        self.path.reverse();
        self.path.push(n as u32);
        self.mark.clear();
        self.mark.resize(n + 1, UNSEEN);
        for (i, &p) in self.path.iter().enumerate() {
            self.mark[p as usize] = i as u32;
        }

        // `reach`: the furthest path index reachable from the path states
        // swept so far through states off the path. Off-path states are
        // explored once: what they reach was reachable from an earlier one.
        let sink = self.path.len() - 1;
        let mut reach = 0usize;
        let mut found = Vec::new();
        for i in 0..sink {
            let p = self.path[i];
            if reach <= i {
                found.push(p);
            }
            self.stack.clear();
            self.stack.push(p);
            while let Some(u) = self.stack.pop() {
                if mdp.is_goal[u as usize] {
                    reach = sink;
                    continue;
                }
                for &t in targets(mdp, u) {
                    match self.mark[t as usize] {
                        EXPLORED => {}
                        UNSEEN => {
                            self.mark[t as usize] = EXPLORED;
                            self.stack.push(t);
                        }
                        at => reach = reach.max(at as usize),
                    }
                }
            }
        }
        found.sort_unstable();
        Some(found)
    }
}

/// The states on every path from the start to a goal in `D(M)`, in state
/// order, or `None` when no goal is reachable. The start and the reached
/// goal (when only one is reachable) are included.
///
/// # Complexity
/// O(V + E): one breadth-first search and one sweep along its path.
pub fn bottlenecks(mdp: &Mdp) -> Option<Vec<u32>> {
    Pass::default().bottlenecks(mdp)
}

/// A candidate implicit subgoal.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The state.
    pub state: u32,
    /// Indices of the human models in which it is a bottleneck, ascending.
    pub bottleneck_in: Vec<usize>,
    /// Share of distinct determinized human models in which it is one.
    pub frequency: f64,
}

/// The support of state `s` of `mdp` (none past its states), sorted and
/// deduplicated into `into`.
fn sorted_support(mdp: &Mdp, s: usize, into: &mut Vec<u32>) {
    into.clear();
    if s < mdp.num_states {
        into.extend_from_slice(targets(mdp, s as u32));
        into.sort_unstable();
        into.dedup();
    }
}

/// One edge's share of a support hash: splitmix64 of the edge.
#[inline]
fn edge_hash(s: usize, t: u32) -> u64 {
    let mut z = ((s as u64) << 32 | u64::from(t)).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Most outcomes of a state deduplicated in place of sorting.
const FEW_TARGETS: usize = 8;

/// A hash of the support graph, equal for equal supports: the sum over
/// its distinct edges, so no state's targets need sorting.
fn support_hash(mdp: &Mdp) -> u64 {
    let mut hash = 0u64;
    let mut sorted = Vec::new();
    for s in 0..mdp.num_states {
        let all = targets(mdp, s as u32);
        if all.len() <= FEW_TARGETS {
            for (k, &t) in all.iter().enumerate() {
                if !all[..k].contains(&t) {
                    hash = hash.wrapping_add(edge_hash(s, t));
                }
            }
        } else {
            sorted_support(mdp, s, &mut sorted);
            for &t in &sorted {
                hash = hash.wrapping_add(edge_hash(s, t));
            }
        }
    }
    hash
}

/// The support hash of each model, over the cores when there is enough
/// work.
fn support_hashes(humans: &[Mdp]) -> Vec<u64> {
    let work = humans
        .first()
        .map_or(0, |h| h.num_states + h.outcome_target.len());
    let threads = threads_for(humans.len(), work);
    if threads == 1 {
        return humans.iter().map(support_hash).collect();
    }
    std::thread::scope(|scope| {
        let parts: Vec<_> = humans
            .chunks(humans.len().div_ceil(threads))
            .map(|part| scope.spawn(move || part.iter().map(support_hash).collect::<Vec<_>>()))
            .collect();
        parts
            .into_iter()
            .flat_map(|part| {
                part.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    })
}

/// Whether two models have the same support graph, compared exactly.
fn same_support(a: &Mdp, b: &Mdp, scratch: &mut (Vec<u32>, Vec<u32>)) -> bool {
    (0..a.num_states.max(b.num_states)).all(|s| {
        sorted_support(a, s, &mut scratch.0);
        sorted_support(b, s, &mut scratch.1);
        scratch.0 == scratch.1
    })
}

/// The determinized model of each human model: models with the same
/// support graph share a group, numbered in order of first appearance.
///
/// # Complexity
/// O(sum over models of E) for a hash of each support (over the cores),
/// and an exact O(E log d) comparison where hashes meet, d the most
/// outcomes of a state.
pub fn model_groups(humans: &[Mdp]) -> Vec<usize> {
    let mut scratch = (Vec::new(), Vec::new());
    let mut by_hash: FxHashMap<u64, Vec<usize>> = FxHashMap::default();
    let mut groups: Vec<usize> = Vec::with_capacity(humans.len());
    let mut distinct = 0;
    for (i, (human, hash)) in humans.iter().zip(support_hashes(humans)).enumerate() {
        let seen = by_hash.entry(hash).or_default();
        match seen
            .iter()
            .find(|&&j| same_support(&humans[j], human, &mut scratch))
        {
            Some(&j) => groups.push(groups[j]),
            None => {
                seen.push(i);
                groups.push(distinct);
                distinct += 1;
            }
        }
    }
    groups
}

/// The threads for `models` distinct models of `work` each.
fn threads_for(models: usize, work: usize) -> usize {
    if models < 2 || models.saturating_mul(work) < PARALLEL_WORK {
        return 1;
    }
    std::thread::available_parallelism()
        .map_or(1, NonZeroUsize::get)
        .min(models)
}

/// The bottlenecks of each group, folded into the candidates in model order.
struct Merge {
    in_models: Vec<Vec<usize>>,
    in_groups: Vec<usize>,
    groups_seen: usize,
    next_model: usize,
}

impl Merge {
    /// Folds in every model, in order, whose group is computed, up to the
    /// first one whose group is not; `Err(i)` at the first unreachable one.
    fn advance(
        &mut self,
        groups: &[usize],
        results: &[Option<Option<Vec<u32>>>],
        on_model: &mut impl FnMut(usize),
    ) -> Result<(), usize> {
        while let Some(&group) = groups.get(self.next_model) {
            let Some(result) = &results[group] else {
                return Ok(());
            };
            let found = result.as_ref().ok_or(self.next_model)?;
            if group == self.groups_seen {
                self.groups_seen += 1;
                for &s in found {
                    self.in_groups[s as usize] += 1;
                }
            }
            for &s in found {
                self.in_models[s as usize].push(self.next_model);
            }
            self.next_model += 1;
            on_model(self.next_model);
        }
        Ok(())
    }
}

/// The candidates `H` of a set of human models: the union of their
/// bottlenecks minus the start and the goals, in state order. Models with
/// the same support graph (the same group in `groups`, from
/// [`model_groups`]) are computed once and count once for `frequency`.
/// `on_model` is called after each human model, in order.
///
/// Returns `Err(i)` for the first human model in which no goal is reachable.
///
/// # Complexity
/// One O(V + E) pass per distinct model, spread over the available cores
/// when there is enough work; the result does not depend on how many.
pub fn candidates(
    humans: &[Mdp],
    groups: &[usize],
    mut on_model: impl FnMut(usize),
) -> Result<Vec<Candidate>, usize> {
    let Some(first) = humans.first() else {
        return Ok(Vec::new());
    };
    let n = first.num_states;
    let groups = &groups[..groups.len().min(humans.len())];
    // The first model of each group, which groups are numbered by.
    let mut representatives: Vec<usize> = Vec::new();
    for (i, &group) in groups.iter().enumerate() {
        if group == representatives.len() {
            representatives.push(i);
        }
    }
    let mut results: Vec<Option<Option<Vec<u32>>>> = vec![None; representatives.len()];
    let mut merge = Merge {
        in_models: vec![Vec::new(); n],
        in_groups: vec![0; n],
        groups_seen: 0,
        next_model: 0,
    };
    let work = n + first.outcome_target.len();
    let threads = threads_for(representatives.len(), work);
    if threads == 1 {
        let mut pass = Pass::default();
        for (group, &i) in representatives.iter().enumerate() {
            results[group] = Some(pass.bottlenecks(&humans[i]));
            merge.advance(groups, &results, &mut on_model)?;
        }
    } else {
        let next = AtomicUsize::new(0);
        let (next, representatives) = (&next, &representatives);
        std::thread::scope(|scope| {
            let (sender, receiver) = mpsc::channel();
            for _ in 0..threads {
                let sender = sender.clone();
                scope.spawn(move || {
                    let mut pass = Pass::default();
                    loop {
                        let group = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&i) = representatives.get(group) else {
                            break;
                        };
                        if sender.send((group, pass.bottlenecks(&humans[i]))).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(sender);
            for (group, found) in receiver {
                results[group] = Some(found);
                if let Err(i) = merge.advance(groups, &results, &mut on_model) {
                    // The rest is not needed: stop handing it out.
                    next.store(representatives.len(), Ordering::Relaxed);
                    return Err(i);
                }
            }
            Ok(())
        })?;
    }
    let distinct = merge.groups_seen as f64;
    let start = first.start as usize;
    Ok(merge
        .in_models
        .into_iter()
        .enumerate()
        .filter(|(s, models)| *s != start && !first.is_goal[*s] && !models.is_empty())
        .map(|(s, models)| Candidate {
            state: s as u32,
            bottleneck_in: models,
            frequency: merge.in_groups[s] as f64 / distinct,
        })
        .collect())
}
