//! A transition list and its outcome distributions, read into the dense
//! model; transitions out of goals are dropped with a warning.

use std::collections::HashMap;

use crate::fields::{pointer_join, FieldError, FieldWarning};
use crate::input::{Outcomes, TransitionInput};
use crate::mdp::{Mdp, MdpBuilder};

/// Tolerance on the sum of an outcome distribution.
pub const PROBABILITY_SUM_TOLERANCE: f64 = 1e-6;

/// Builds the dense model of a transition list. O(transitions + outcomes).
pub(super) fn parse_transitions(
    transitions: &[TransitionInput],
    index: &HashMap<String, u32>,
    start: u32,
    goals: &[u32],
    at: &str,
    errors: &mut Vec<FieldError>,
    warnings: &mut Vec<FieldWarning>,
) -> Option<Mdp> {
    let before = errors.len();
    let n = index.len();
    let mut is_goal = vec![false; n];
    for &g in goals {
        is_goal[g as usize] = true;
    }
    // Per state, the accepted transitions (input index, outcomes) in input order.
    type Accepted = (usize, Vec<(u32, f64)>);
    let mut by_state: Vec<Vec<Accepted>> = vec![Vec::new(); n];
    let mut seen: rustc_hash::FxHashMap<(u32, &str), usize> = Default::default();
    for (j, t) in transitions.iter().enumerate() {
        // Pointers are made only for errors: a valid model of millions of
        // transitions makes none.
        let t_at = || pointer_join(at, j);
        let from = match index.get(&t.from) {
            Some(&s) => Some(s),
            None => {
                errors.push(FieldError::new(
                    pointer_join(&t_at(), "from"),
                    format!("unknown state {:?}", t.from),
                ));
                None
            }
        };
        if t.action.is_empty() {
            errors.push(FieldError::new(
                pointer_join(&t_at(), "action"),
                "an action name must not be empty",
            ));
        }
        let outcomes = parse_outcomes(
            &t.outcomes,
            index,
            || pointer_join(&t_at(), "outcomes"),
            errors,
        );
        let Some(from) = from else { continue };
        if let Some(first) = seen.insert((from, t.action.as_str()), j) {
            errors.push(FieldError::new(
                t_at(),
                format!(
                    "duplicate transition for ({:?}, {:?}), first at {at}/{first}",
                    t.from, t.action
                ),
            ));
            continue;
        }
        let Some(outcomes) = outcomes else { continue };
        if is_goal[from as usize] {
            warnings.push(FieldWarning::new(
                t_at(),
                format!(
                    "transitions out of goal state {:?} are ignored (goals are absorbing)",
                    t.from
                ),
            ));
            continue;
        }
        by_state[from as usize].push((j, outcomes));
    }
    if errors.len() != before {
        return None;
    }
    let mut builder = MdpBuilder::new(n, start, is_goal);
    for actions in &by_state {
        for (j, outcomes) in actions {
            builder.action(&transitions[*j].action, outcomes.iter().copied());
        }
        builder.end_state();
    }
    Some(builder.finish())
}

fn parse_outcomes(
    outcomes: &Outcomes,
    index: &HashMap<String, u32>,
    at: impl Fn() -> String,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<(u32, f64)>> {
    let before = errors.len();
    if outcomes.0.is_empty() {
        errors.push(FieldError::new(at(), "at least one outcome is needed"));
        return None;
    }
    let mut result = Vec::with_capacity(outcomes.0.len());
    let mut sum = 0.0;
    for (id, p) in &outcomes.0 {
        let target = index.get(id).copied();
        if target.is_none() {
            errors.push(FieldError::new(
                pointer_join(&at(), id),
                format!("unknown state {id:?}"),
            ));
        }
        if !(*p > 0.0 && *p <= 1.0) {
            errors.push(FieldError::new(
                pointer_join(&at(), id),
                format!("a probability must be in (0, 1], got {p}"),
            ));
            continue;
        }
        sum += p;
        if let Some(t) = target {
            result.push((t, *p));
        }
    }
    if errors.len() == before && (sum - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        errors.push(FieldError::new(
            at(),
            format!("probabilities must sum to 1 (within {PROBABILITY_SUM_TOLERANCE}), they sum to {sum}"),
        ));
    }
    (errors.len() == before).then_some(result)
}
