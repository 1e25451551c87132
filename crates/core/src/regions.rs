//! Regions of the robot model that do not depend on a candidate set.

use super::mdp::Mdp;

/// The greatest set of non-goal states from which the goals can be avoided
/// forever: every state in it with actions has one whose whole support
/// stays in it (dead ends qualify). A worklist fixpoint, O(V + E).
pub fn goal_avoiding_region(mdp: &Mdp) -> Vec<bool> {
    let n = mdp.num_states;
    let mut region: Vec<bool> = mdp.is_goal.iter().map(|&g| !g).collect();
    let (owner, users) = action_graph(mdp);
    let mut usable = vec![true; mdp.num_actions()];
    let mut alive: Vec<usize> = (0..n as u32).map(|s| mdp.actions(s).len()).collect();
    let mut queue: Vec<u32> = (0..n as u32).filter(|&s| !region[s as usize]).collect();
    while let Some(t) = queue.pop() {
        for &a in &users[t as usize] {
            if std::mem::replace(&mut usable[a as usize], false) {
                let s = owner[a as usize] as usize;
                alive[s] -= 1;
                if alive[s] == 0 && region[s] {
                    region[s] = false;
                    queue.push(s as u32);
                }
            }
        }
    }
    region
}

/// Whether some policy reaches a goal from the start with probability 1:
/// the Prob1E greatest fixpoint on the model itself (the product model
/// computes the same for candidate sets). Each round keeps the states that
/// reach a goal along actions whose whole support stays in the region;
/// O(V + E) per round.
pub fn reaches_goal_almost_surely(mdp: &Mdp) -> bool {
    let n = mdp.num_states;
    let (owner, users) = action_graph(mdp);
    let mut region = vec![true; n];
    loop {
        let stays: Vec<bool> = (0..mdp.num_actions())
            .map(|a| {
                mdp.outcomes(a)
                    .all(|o| region[mdp.outcome_target[o] as usize])
            })
            .collect();
        let mut reaches: Vec<bool> = (0..n).map(|s| mdp.is_goal[s] && region[s]).collect();
        let mut queue: Vec<u32> = (0..n as u32).filter(|&s| reaches[s as usize]).collect();
        while let Some(t) = queue.pop() {
            for &a in &users[t as usize] {
                let s = owner[a as usize] as usize;
                if stays[a as usize] && !reaches[s] {
                    reaches[s] = true;
                    queue.push(s as u32);
                }
            }
        }
        if reaches == region {
            return region[mdp.start as usize];
        }
        region = reaches;
    }
}

/// Per action its state, and per state the actions with an outcome there.
fn action_graph(mdp: &Mdp) -> (Vec<u32>, Vec<Vec<u32>>) {
    let mut owner = vec![0u32; mdp.num_actions()];
    let mut users: Vec<Vec<u32>> = vec![Vec::new(); mdp.num_states];
    for s in 0..mdp.num_states as u32 {
        for a in mdp.actions(s) {
            owner[a] = s;
            for o in mdp.outcomes(a) {
                users[mdp.outcome_target[o] as usize].push(a as u32);
            }
        }
    }
    (owner, users)
}
