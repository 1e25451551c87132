//! The bottleneck phase as petgraph computes it: a graph per distinct
//! model, `simple_fast` dominators of a sink joined from the goals, models
//! grouped by their sorted edge lists: the reference the core's own pass
//! is tested against.

use std::collections::HashMap;

use implicit_goals_core::bottlenecks::Candidate;
use implicit_goals_core::mdp::Mdp;
use petgraph::algo::dominators::simple_fast;
use petgraph::graph::{DiGraph, NodeIndex};

/// The dominators of the sink other than itself, in state order, or `None`
/// when no goal is reachable.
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

/// Models grouped by their sorted, deduplicated edge lists, numbered in
/// order of first appearance.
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

/// The candidates, one dominator pass per group, in model order; `Err(i)`
/// for the first model that reaches no goal.
pub fn candidates(humans: &[Mdp], groups: &[usize]) -> Result<Vec<Candidate>, usize> {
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
