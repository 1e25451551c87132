//! The paper's method, for honest speed ratios: bottlenecks by one value
//! iteration per tested state per human model, achievability of every
//! candidate subset by product value iteration (skipping supersets of
//! unachievable sets), and the query MDP solved by value iteration over all
//! 3^n knowledge states. Deliberately plain; it shares only the product
//! model with the fast path.

use std::collections::HashSet;
use std::time::Instant;

use implicit_goals_core::mdp::Mdp;
use implicit_goals_core::product::Product;
use implicit_goals_core::Task;

use super::report::PhaseMs;

/// Most candidates the baseline takes on (2^n subsets, 3^n knowledge states).
pub const MAX_CANDIDATES: usize = 12;

/// What the baseline computes, for comparison.
#[derive(Debug, Clone)]
pub struct BaselineResult {
    /// Candidate states in state order.
    pub candidates: Vec<u32>,
    /// `Q({}, {})` of the optimal strategy.
    pub expected_cost: f64,
    /// Time per phase.
    pub ms: PhaseMs,
}

/// Whether removing `avoid` leaves the goal reachable, by value iteration
/// on the support graph: goals are worth 1, `avoid` 0, every other state
/// the discounted best of its successors.
fn goal_value_avoiding(mdp: &Mdp, avoid: u32, discount: f64) -> f64 {
    let n = mdp.num_states;
    let mut value: Vec<f64> = (0..n)
        .map(|s| if mdp.is_goal[s] { 1.0 } else { 0.0 })
        .collect();
    loop {
        let mut changed = false;
        for s in 0..n as u32 {
            if s == avoid || mdp.is_goal[s as usize] {
                continue;
            }
            let mut best = 0.0f64;
            for a in mdp.actions(s) {
                for o in mdp.outcomes(a) {
                    let t = mdp.outcome_target[o];
                    if t != avoid {
                        best = best.max(discount * value[t as usize]);
                    }
                }
            }
            if best > value[s as usize] + 1e-15 {
                value[s as usize] = best;
                changed = true;
            }
        }
        if !changed {
            return value[mdp.start as usize];
        }
    }
}

fn ms_since(from: Instant) -> f64 {
    from.elapsed().as_secs_f64() * 1e3
}

/// Runs the paper's method on a validated task.
pub fn run(task: &Task) -> Result<BaselineResult, String> {
    let options = &task.options;
    let started = Instant::now();
    let n = task.robot.num_states;
    let start = task.robot.start;
    let mut is_candidate = vec![false; n];
    for human in &task.humans {
        for s in 0..n as u32 {
            if s != start
                && !human.is_goal[s as usize]
                && goal_value_avoiding(human, s, 0.95) <= 0.0
            {
                is_candidate[s as usize] = true;
            }
        }
    }
    let candidates: Vec<u32> = (0..n as u32)
        .filter(|&s| is_candidate[s as usize])
        .collect();
    let bottlenecks_ms = ms_since(started);
    let k = candidates.len();
    if k > MAX_CANDIDATES {
        return Err(format!(
            "{k} candidates: past the baseline's {MAX_CANDIDATES}"
        ));
    }

    let phase = Instant::now();
    let mut bit_of_state = vec![0u64; n];
    for (i, &s) in candidates.iter().enumerate() {
        bit_of_state[s as usize] = 1 << i;
    }
    // Every subset by size, skipping supersets of unachievable ones.
    let mut achievable: HashSet<u64> = HashSet::new();
    let mut unachievable: Vec<u64> = Vec::new();
    let mut subsets: Vec<u64> = (0..1u64 << k).collect();
    subsets.sort_by_key(|s| s.count_ones());
    for set in subsets {
        if unachievable.iter().any(|&u| u & !set == 0) {
            continue;
        }
        let product = Product::build(&task.robot, &bit_of_state, set, usize::MAX, None, None)
            .map_err(|e| e.to_string())?;
        match product
            .solve(options.achievement, options.discount)
            .map_err(|e| e.to_string())?
        {
            Some(_) => {
                achievable.insert(set);
            }
            None => unachievable.push(set),
        }
    }
    let achievability_ms = ms_since(phase);

    // The query MDP: knowledge state = per candidate unknown (0), yes (1),
    // no (2), in base 3; value iteration until nothing moves.
    let phase = Instant::now();
    let cost = |i: usize| {
        options
            .costs
            .iter()
            .find(|(_, s, _)| *s == candidates[i])
            .map_or(options.cost, |e| e.2)
    };
    let prior = |i: usize| {
        let default = match options.prior {
            implicit_goals_core::validate::options::Prior::Fixed(p) => p,
            implicit_goals_core::validate::options::Prior::Frequency => f64::NAN,
        };
        options
            .priors
            .iter()
            .find(|(_, s, _)| *s == candidates[i])
            .map_or(default, |e| e.2)
    };
    if (0..k).any(|i| prior(i).is_nan()) {
        return Err("the baseline takes fixed priors only".into());
    }
    let states = 3usize.pow(k as u32);
    let decode = |code: usize| {
        let (mut known, mut denied, mut c) = (0u64, 0u64, code);
        for i in 0..k {
            match c % 3 {
                1 => known |= 1 << i,
                2 => denied |= 1 << i,
                _ => {}
            }
            c /= 3;
        }
        (known, denied)
    };
    let all = (1u64 << k) - 1;
    let finished: Vec<bool> = (0..states)
        .map(|code| {
            let (known, denied) = decode(code);
            achievable.contains(&(all & !denied)) || !achievable.contains(&known)
        })
        .collect();
    let mut value = vec![0.0f64; states];
    loop {
        let mut changed = false;
        for code in 0..states {
            if finished[code] {
                continue;
            }
            let mut best = f64::INFINITY;
            let mut place = 1usize;
            for i in 0..k {
                if (code / place).is_multiple_of(3) {
                    let (yes, no) = (code + place, code + 2 * place);
                    let q = cost(i) + prior(i) * value[yes] + (1.0 - prior(i)) * value[no];
                    best = best.min(q);
                }
                place *= 3;
            }
            if (best - value[code]).abs() > 1e-12 {
                value[code] = best;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let strategy_ms = ms_since(phase);
    Ok(BaselineResult {
        candidates,
        expected_cost: value[0],
        ms: PhaseMs {
            bottlenecks: bottlenecks_ms,
            achievability: achievability_ms,
            strategy: strategy_ms,
            total: ms_since(started),
        },
    })
}
