//! An independent check of a policy on its own Markov chain, from the base
//! model and the rules alone (it shares no code with the product search):
//! every reached non-absorbing state has a rule, no goal is entered before
//! every subgoal is visited (in order, for an ordered policy), and `Good` is
//! reachable (possible) or reached with probability 1 (almost_sure).

use rustc_hash::{FxHashMap, FxHashSet};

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
    let mut table = ChainIndex::new(mdp.num_states, order, rules.len());
    for (k, r) in rules.iter().enumerate() {
        // A rule of the other kind of memory is never looked up.
        let m = match (r.memory, order) {
            (Memory::Visited(visited), None) => visited.bits(),
            (Memory::Progress(i), Some(_)) => u64::from(i),
            _ => continue,
        };
        table.insert((r.state, m), k as u32);
    }
    let enter = |m: u64, t: u32| match order {
        None => m | (bit_of_state[t as usize] & set),
        Some(order) if order.get(m as usize) == Some(&t) => m + 1,
        Some(_) => m,
    };
    let complete = |m: u64| match order {
        None => m == set,
        Some(order) => m as usize == order.len(),
    };
    let start = (mdp.start, enter(0, mdp.start));
    let mut seen = ChainIndex::new(mdp.num_states, order, rules.len());
    seen.get_or_insert(start, 0);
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
        let action = table.get((s, m)).map(|k| rules[k as usize].action).ok_or(
            PolicyError::MissingRule {
                state: s,
                visited: m,
            },
        )?;
        if !mdp.actions(s).contains(&(action as usize)) {
            return Err(PolicyError::ForeignAction { state: s });
        }
        for o in mdp.outcomes(action as usize) {
            let t = mdp.outcome_target[o];
            let q = (t, enter(m, t));
            if mode == Achievement::AlmostSure {
                edges.push(((s, m), q));
            }
            let fresh = order.len() as u32;
            if seen.get_or_insert(q, fresh) == fresh {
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
        let mut reverse: FxHashMap<(u32, u64), Vec<(u32, u64)>> = FxHashMap::default();
        for (from, to) in edges {
            reverse.entry(to).or_default().push(from);
        }
        let mut can_reach: FxHashSet<(u32, u64)> = good.iter().copied().collect();
        let mut stack = good;
        while let Some(q) = stack.pop() {
            for &p in reverse.get(&q).map(Vec::as_slice).unwrap_or_default() {
                if can_reach.insert(p) {
                    stack.push(p);
                }
            }
        }
        if can_reach.len() != order.len() {
            return Err(PolicyError::NotAlmostSure);
        }
    }
    Ok(())
}

/// Numbers the (state, memory) pairs of a policy's chain. An ordered
/// policy's memory is a progress `0..=k`, so where the states times `k + 1`
/// are not many more than the policy's rules, a flat table replaces the
/// hash map: chains of millions of states look one up per outcome.
pub(crate) enum ChainIndex {
    /// Visited sets, or progress over too many states.
    Hashed(FxHashMap<(u32, u64), u32>),
    /// `slots[s * layers + i]`, `u32::MAX` where unset.
    Dense { layers: usize, slots: Vec<u32> },
}

/// A flat table may have this many slots per rule (4 bytes each) and at
/// most [`DENSE_SLOTS`].
const SLOTS_PER_RULE: usize = 16;
const DENSE_SLOTS: usize = 1 << 25;

impl ChainIndex {
    /// An empty index for the chain of a policy with `rules` rules.
    pub(crate) fn new(num_states: usize, order: Option<&[u32]>, rules: usize) -> ChainIndex {
        if let Some(order) = order {
            let layers = order.len() + 1;
            let slots = num_states.saturating_mul(layers);
            let allowed = rules.saturating_mul(SLOTS_PER_RULE).max(1 << 16);
            if slots <= allowed.min(DENSE_SLOTS) {
                return ChainIndex::Dense {
                    layers,
                    slots: vec![u32::MAX; slots],
                };
            }
        }
        ChainIndex::Hashed(FxHashMap::default())
    }

    #[inline]
    fn slot(layers: usize, slots: &[u32], (s, m): (u32, u64)) -> Option<usize> {
        let slot = (s as usize)
            .saturating_mul(layers)
            .saturating_add(m as usize);
        (m < layers as u64 && slot < slots.len()).then_some(slot)
    }

    /// The number of `key`, which becomes `fresh` if it has none.
    #[inline]
    pub(crate) fn get_or_insert(&mut self, key: (u32, u64), fresh: u32) -> u32 {
        match self {
            ChainIndex::Hashed(map) => *map.entry(key).or_insert(fresh),
            ChainIndex::Dense { layers, slots } => {
                let slot = Self::slot(*layers, slots, key).expect("a state and progress in range");
                let slot = &mut slots[slot];
                if *slot == u32::MAX {
                    *slot = fresh;
                }
                *slot
            }
        }
    }

    /// Sets the number of `key`; one outside the table is dropped (it is
    /// never looked up).
    pub(crate) fn insert(&mut self, key: (u32, u64), value: u32) {
        match self {
            ChainIndex::Hashed(map) => {
                map.insert(key, value);
            }
            ChainIndex::Dense { layers, slots } => {
                if let Some(slot) = Self::slot(*layers, slots, key) {
                    slots[slot] = value;
                }
            }
        }
    }

    /// The number of `key`, if it has one.
    #[inline]
    pub(crate) fn get(&self, key: (u32, u64)) -> Option<u32> {
        match self {
            ChainIndex::Hashed(map) => map.get(&key).copied(),
            ChainIndex::Dense { layers, slots } => {
                let slot = Self::slot(*layers, slots, key)?;
                (slots[slot] != u32::MAX).then_some(slots[slot])
            }
        }
    }
}
