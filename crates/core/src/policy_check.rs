//! An independent check of a policy on its own Markov chain, from the base
//! model and the rules alone (it shares no code with the product search):
//! every reached non-absorbing state has a rule, no goal is entered before
//! every subgoal is visited (in order, for an ordered policy), and `Good` is
//! reachable (possible) or reached with probability 1 (almost_sure).

use std::collections::{HashMap, HashSet};

use super::input::Achievement;
use super::mdp::Mdp;
use super::product::{Memory, Rule};

/// Why a policy fails its check.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PolicyError {
    /// A reached non-absorbing state has no rule.
    #[error("no rule for state {state} with visited set {visited:#x}")]
    MissingRule {
        /// Base state.
        state: u32,
        /// Visited mask.
        visited: u64,
    },
    /// A rule names an action the state does not have.
    #[error("the rule for state {state} names an action it does not have")]
    ForeignAction {
        /// Base state.
        state: u32,
    },
    /// A goal is entered before every subgoal is visited.
    #[error("the policy can enter a goal without visiting every subgoal")]
    ReachesBad,
    /// `Good` is never reached.
    #[error("the policy never reaches a goal with every subgoal visited")]
    NeverGood,
    /// Some reached state cannot reach `Good` (almost_sure only).
    #[error("the policy reaches the goal with probability below 1")]
    NotAlmostSure,
}

/// Checks `rules` for the candidate set `set` in `mode`. With `order`, the
/// rules are an ordered policy's: their memory is the progress along
/// `order` (states), which moves on only when its next member is entered.
///
/// # Complexity
/// O(C log C) for the chain's `C` reached states and their outcomes.
pub fn check_policy(
    mdp: &Mdp,
    bit_of_state: &[u64],
    set: u64,
    order: Option<&[u32]>,
    mode: Achievement,
    rules: &[Rule],
) -> Result<(), PolicyError> {
    let table: HashMap<(u32, Memory), u32> = rules
        .iter()
        .map(|r| ((r.state, r.memory), r.action))
        .collect();
    let enter = |m: u64, t: u32| match order {
        None => m | (bit_of_state[t as usize] & set),
        Some(order) if order.get(m as usize) == Some(&t) => m + 1,
        Some(_) => m,
    };
    let complete = |m: u64| match order {
        None => m == set,
        Some(order) => m as usize == order.len(),
    };
    let ordered = order.is_some();
    let start = (mdp.start, enter(0, mdp.start));
    let mut seen: HashSet<(u32, u64)> = HashSet::from([start]);
    let mut order = vec![start];
    let mut edges: Vec<((u32, u64), (u32, u64))> = Vec::new();
    let mut good = Vec::new();
    let mut next = 0;
    while next < order.len() {
        let (s, m) = order[next];
        next += 1;
        if mdp.is_goal[s as usize] {
            if !complete(m) {
                return Err(PolicyError::ReachesBad);
            }
            good.push((s, m));
            continue;
        }
        if mdp.actions(s).is_empty() {
            continue;
        }
        let &action = table
            .get(&(s, Memory::of(m, ordered)))
            .ok_or(PolicyError::MissingRule {
                state: s,
                visited: m,
            })?;
        if !mdp.actions(s).contains(&(action as usize)) {
            return Err(PolicyError::ForeignAction { state: s });
        }
        for o in mdp.outcomes(action as usize) {
            let t = mdp.outcome_target[o];
            let q = (t, enter(m, t));
            edges.push(((s, m), q));
            if seen.insert(q) {
                order.push(q);
            }
        }
    }
    if good.is_empty() {
        return Err(PolicyError::NeverGood);
    }
    if mode == Achievement::AlmostSure {
        // In a finite chain, Good is reached with probability 1 iff every
        // reached state can reach Good.
        let mut reverse: HashMap<(u32, u64), Vec<(u32, u64)>> = HashMap::new();
        for (from, to) in edges {
            reverse.entry(to).or_default().push(from);
        }
        let mut can_reach: HashSet<(u32, u64)> = good.iter().copied().collect();
        let mut stack = good;
        while let Some(q) = stack.pop() {
            for &p in reverse.get(&q).map(Vec::as_slice).unwrap_or_default() {
                if can_reach.insert(p) {
                    stack.push(p);
                }
            }
        }
        if can_reach.len() != seen.len() {
            return Err(PolicyError::NotAlmostSure);
        }
    }
    Ok(())
}
