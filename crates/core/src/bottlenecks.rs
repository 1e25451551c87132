//! Bottlenecks (docs/method.md): the dominators of a virtual sink that every goal
//! points to, on the support graph `D(M)`, one dominator pass per distinct
//! determinized model.

use std::collections::HashMap;

use petgraph::algo::dominators::simple_fast;
use petgraph::graph::{DiGraph, NodeIndex};

use super::mdp::Mdp;

/// The states on every path from the start to a goal in `D(M)`, in state
/// order, or `None` when no goal is reachable. The start and the reached
/// goal (when only one is reachable) are included.
///
/// # Complexity
/// Builds the support graph in O(V + E) and runs Cooper-Harvey-Kennedy
/// (`petgraph::algo::dominators::simple_fast`): O(V²) worst case, near
/// linear on the graphs we see.
pub fn bottlenecks(mdp: &Mdp) -> Option<Vec<u32>> {
    let n = mdp.num_states;
    let mut graph: DiGraph<(), ()> = DiGraph::with_capacity(n + 1, mdp.outcome_target.len() + n);
    for _ in 0..=n {
        graph.add_node(());
    }
    let sink = NodeIndex::new(n);
    for s in 0..n as u32 {
        if mdp.is_goal[s as usize] {
            graph.add_edge(NodeIndex::new(s as usize), sink, ());
            continue;
        }
        for a in mdp.actions(s) {
            for o in mdp.outcomes(a) {
                let t = mdp.outcome_target[o] as usize;
                graph.add_edge(NodeIndex::new(s as usize), NodeIndex::new(t), ());
            }
        }
    }
    let dominators = simple_fast(&graph, NodeIndex::new(mdp.start as usize));
    let mut result: Vec<u32> = dominators
        .dominators(sink)?
        .filter(|&node| node != sink)
        .map(|node| node.index() as u32)
        .collect();
    result.sort_unstable();
    Some(result)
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

/// The determinized model of each human model: models with the same
/// support graph share a group, numbered in order of first appearance.
///
/// # Complexity
/// O(sum over models of E log E).
pub fn model_groups(humans: &[Mdp]) -> Vec<usize> {
    let mut groups: HashMap<Vec<(u32, u32)>, usize> = HashMap::new();
    humans
        .iter()
        .map(|human| {
            let next = groups.len();
            *groups.entry(human.support_edges()).or_insert(next)
        })
        .collect()
}

/// The candidates `H` of a set of human models: the union of their
/// bottlenecks minus the start and the goals, in state order. Models with
/// the same support graph (the same group in `groups`, from
/// [`model_groups`]) are computed once and count once for `frequency`.
/// `on_model` is called after each human model.
///
/// Returns `Err(i)` for the first human model in which no goal is reachable.
///
/// # Complexity
/// O(sum over models of E log E) to group models, plus one dominator pass
/// per distinct model.
pub fn candidates(
    humans: &[Mdp],
    groups: &[usize],
    mut on_model: impl FnMut(usize),
) -> Result<Vec<Candidate>, usize> {
    let Some(first) = humans.first() else {
        return Ok(Vec::new());
    };
    let n = first.num_states;
    let mut group_bottlenecks: Vec<Vec<u32>> = Vec::new();
    let mut in_models: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut in_groups: Vec<usize> = vec![0; n];
    for (i, (human, &group)) in humans.iter().zip(groups).enumerate() {
        if group == group_bottlenecks.len() {
            let found = bottlenecks(human).ok_or(i)?;
            for &s in &found {
                in_groups[s as usize] += 1;
            }
            group_bottlenecks.push(found);
        }
        for &s in &group_bottlenecks[group] {
            in_models[s as usize].push(i);
        }
        on_model(i + 1);
    }
    let distinct = group_bottlenecks.len() as f64;
    let start = first.start as usize;
    Ok(in_models
        .into_iter()
        .enumerate()
        .filter(|(s, models)| *s != start && !first.is_goal[*s] && !models.is_empty())
        .map(|(s, models)| Candidate {
            state: s as u32,
            bottleneck_in: models,
            frequency: in_groups[s] as f64 / distinct,
        })
        .collect())
}
