//! The core's bottleneck pass against petgraph's dominators and the
//! definition (a state is a bottleneck iff removing it disconnects the start
//! from every goal), on models built to reach the edges: one state, the
//! start a goal, no goal reachable, long chains, parallel paths, self-loops,
//! identical models and models one edge apart.

use implicit_goals_core::bottlenecks::{bottlenecks, candidates, model_groups};
use implicit_goals_core::mdp::{Mdp, MdpBuilder};
use proptest::prelude::*;
use proptest::sample::Index;

use super::petgraph_bottlenecks as reference;

/// A model's actions: `raw[s][a]` lists the targets of action `a` of `s`.
type Raw = Vec<Vec<Vec<u32>>>;

fn build(start: u32, goal: &[bool], raw: &Raw, goals_act: bool) -> Mdp {
    let mut builder = MdpBuilder::new(goal.len(), start, goal.to_vec());
    for (s, actions) in raw.iter().enumerate() {
        if !goal[s] || goals_act {
            for (a, targets) in actions.iter().enumerate() {
                let p = 1.0 / targets.len() as f64;
                builder.action(&format!("a{a}"), targets.iter().map(|&t| (t, p)));
            }
        }
        builder.end_state();
    }
    builder.finish()
}

/// Sparse random actions, most states with none beyond the backbone.
fn extras(n: usize) -> impl Strategy<Value = Raw> {
    // Wide actions make states with more targets than are deduplicated
    // in place.
    let action = prop_oneof![
        4 => prop::collection::vec(0..n as u32, 1..=3),
        1 => prop::collection::vec(0..n as u32, 4..=12),
    ];
    let state = prop_oneof![3 => Just(Vec::new()), 1 => prop::collection::vec(action, 1..=2)];
    prop::collection::vec(state, n)
}

/// A backbone: none, a chain, a chain with skips (parallel paths), or a
/// chain whose states also loop on themselves.
fn backbone(n: usize, kind: u8) -> Raw {
    (0..n as u32)
        .map(|s| {
            let next = (s + 1) % n as u32;
            match kind {
                1 => vec![vec![next]],
                2 => vec![vec![next], vec![(s + 2) % n as u32]],
                3 => vec![vec![next, s]],
                _ => Vec::new(),
            }
        })
        .collect()
}

#[derive(Debug, Clone)]
struct Instance {
    start: u32,
    goal: Vec<bool>,
    goals_act: bool,
    models: Vec<Raw>,
}

impl Instance {
    fn humans(&self) -> Vec<Mdp> {
        self.models
            .iter()
            .map(|raw| build(self.start, &self.goal, raw, self.goals_act))
            .collect()
    }
}

/// Each model is the first one again, the first one with one edge
/// retargeted, or the first one with one edge dropped or added.
fn vary(base: &Raw, how: u8, at: Index, action: Index, to: u32) -> Raw {
    let mut raw = base.clone();
    let s = at.index(raw.len());
    match how {
        0 => {}
        1 | 2 if !raw[s].is_empty() => {
            let a = action.index(raw[s].len());
            if how == 1 {
                raw[s][a][0] = to;
            } else if raw[s][a].len() > 1 {
                raw[s][a].pop();
            } else {
                raw[s].remove(a);
            }
        }
        _ => raw[s].push(vec![to]),
    }
    raw
}

fn instance() -> impl Strategy<Value = Instance> {
    (1usize..=10, 0u8..4)
        .prop_flat_map(|(n, kind)| {
            let variation = (0u8..4, any::<Index>(), any::<Index>(), 0..n as u32);
            (
                0..n as u32,
                prop::collection::vec(prop::bool::weighted(0.25), n),
                any::<bool>(),
                extras(n),
                prop::collection::vec(
                    prop_oneof![3 => variation.prop_map(Ok), 1 => extras(n).prop_map(Err)],
                    0..6,
                ),
                Just(backbone(n, kind)),
            )
        })
        .prop_map(|(start, goal, goals_act, extra, others, spine)| {
            let base: Raw = spine
                .into_iter()
                .zip(extra)
                .map(|(mut a, b)| {
                    a.extend(b);
                    a
                })
                .collect();
            let mut models = vec![base.clone()];
            for other in others {
                models.push(match other {
                    Ok((how, at, action, to)) => vary(&base, how, at, action, to),
                    Err(fresh) => fresh,
                });
            }
            Instance {
                start,
                goal,
                goals_act,
                models,
            }
        })
}

/// A goal reachable from the start never entering `avoid`; goals absorb.
fn reaches_goal_avoiding(mdp: &Mdp, avoid: Option<u32>) -> bool {
    if Some(mdp.start) == avoid {
        return false;
    }
    let mut seen = vec![false; mdp.num_states];
    let mut stack = vec![mdp.start];
    seen[mdp.start as usize] = true;
    while let Some(s) = stack.pop() {
        if mdp.is_goal[s as usize] {
            return true;
        }
        for a in mdp.actions(s) {
            for o in mdp.outcomes(a) {
                let t = mdp.outcome_target[o];
                if Some(t) != avoid && !seen[t as usize] {
                    seen[t as usize] = true;
                    stack.push(t);
                }
            }
        }
    }
    false
}

/// Bottlenecks by definition.
fn brute_bottlenecks(mdp: &Mdp) -> Option<Vec<u32>> {
    reaches_goal_avoiding(mdp, None).then(|| {
        (0..mdp.num_states as u32)
            .filter(|&s| !reaches_goal_avoiding(mdp, Some(s)))
            .collect()
    })
}

/// The pass against the reference on `humans`: each model's bottlenecks,
/// the groups, the candidates and the progress calls.
fn assert_same(humans: &[Mdp], brute: bool) -> Result<(), TestCaseError> {
    for human in humans {
        let ours = bottlenecks(human);
        prop_assert_eq!(&ours, &reference::bottlenecks(human));
        if brute {
            prop_assert_eq!(&ours, &brute_bottlenecks(human));
        }
    }
    let groups = model_groups(humans);
    prop_assert_eq!(&groups, &reference::model_groups(humans));
    let mut calls = Vec::new();
    let ours = candidates(humans, &groups, |done| calls.push(done));
    let expected = reference::candidates(humans, &groups);
    let done = match expected {
        Ok(_) => humans.len(),
        Err(i) => i,
    };
    prop_assert_eq!(ours, expected);
    prop_assert_eq!(calls, (1..=done).collect::<Vec<_>>());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Same bottlenecks, groups, candidates and errors as petgraph's
    /// dominators and as the definition.
    #[test]
    fn the_bottleneck_pass_is_petgraphs_and_the_definitions(instance in instance()) {
        assert_same(&instance.humans(), true)?;
    }
}

/// A `side` × `side` grid whose cells move to their free neighbours, with
/// walls drawn from `seed`: large enough for the pass to use threads.
fn grid(side: usize, seed: u64) -> Raw {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut wall = vec![false; side * side];
    for (cell, wall) in wall.iter_mut().enumerate() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let last = side * side - 1;
        let kept = [0, 1, side, last, last - 1, last - side];
        *wall = !kept.contains(&cell) && state.is_multiple_of(8);
    }
    (0..side * side)
        .map(|cell| {
            if wall[cell] {
                return Vec::new();
            }
            let (r, c) = (cell / side, cell % side);
            let mut moves = Vec::new();
            if r > 0 {
                moves.push(cell - side);
            }
            if c + 1 < side {
                moves.push(cell + 1);
            }
            if r + 1 < side {
                moves.push(cell + side);
            }
            if c > 0 {
                moves.push(cell - 1);
            }
            moves
                .into_iter()
                .filter(|&t| !wall[t])
                .map(|t| vec![t as u32])
                .collect()
        })
        .collect()
}

/// Many large models, some repeated, some one edge apart, one with no way
/// to the goal: the threaded pass gives the reference's result, in order.
#[test]
fn many_large_models_give_the_references_candidates() {
    let side = 100;
    let mut goal = vec![false; side * side];
    goal[side * side - 1] = true;
    let mut models: Vec<Raw> = (0..12).map(|i| grid(side, i % 7)).collect();
    models[9][1].clear();
    models[10][0].pop();
    let mut humans: Vec<Mdp> = models.iter().map(|m| build(0, &goal, m, false)).collect();
    assert_same(&humans, false).unwrap();
    // A goal behind walls from the eleventh model on.
    let mut walled = models[3].clone();
    for s in [side * side - 2, side * side - 1 - side] {
        walled[s].clear();
        for actions in &mut walled {
            actions.retain(|targets| targets[0] as usize != s);
        }
    }
    humans[10] = build(0, &goal, &walled, false);
    assert_eq!(candidates(&humans, &model_groups(&humans), |_| {}), Err(10));
    assert_same(&humans, false).unwrap();
}

/// A chain of 100,000 states: every state is a bottleneck, with no
/// recursion to overflow.
#[test]
fn a_long_chain_is_all_bottlenecks() {
    let n = 100_000;
    let mut goal = vec![false; n];
    goal[n - 1] = true;
    let raw: Raw = (0..n as u32)
        .map(|s| {
            if s + 1 < n as u32 {
                vec![vec![s + 1, s]]
            } else {
                Vec::new()
            }
        })
        .collect();
    let human = build(0, &goal, &raw, false);
    assert_eq!(bottlenecks(&human), Some((0..n as u32).collect()));
    assert_eq!(bottlenecks(&human), reference::bottlenecks(&human));
}
