//! gymnasium's toy-text `P` tables (`env.unwrapped.P`, written out with
//! `json.dumps`): `P[state][action]` lists `[probability, next_state,
//! reward, terminated]`.

use super::tabular::{add_outcome, Place, Tabular};
use crate::fields::{pointer_join, FieldError};
use crate::input::{GymnasiumInput, Outcomes, StateInput, StateObject, TransitionInput};
use crate::sizes::SizeLimits;

/// Reads a `P` table; errors point into it (`at` is `/…/gymnasium`).
pub fn read(
    input: &GymnasiumInput,
    at: &str,
    limits: &SizeLimits,
    errors: &mut Vec<FieldError>,
) -> Option<Tabular> {
    let p_at = pointer_join(at, "P");
    let n = input.p.0.len();
    if n > limits.states {
        errors.push(FieldError::new(
            &p_at,
            format!("at most {} states, got {n}", limits.states),
        ));
        return None;
    }
    // State `k` is the entry with key `k`: the keys are 0 to n - 1.
    let mut by_number: Vec<Option<usize>> = vec![None; n];
    for (position, (key, _)) in input.p.0.iter().enumerate() {
        match key.parse::<usize>() {
            Ok(k) if k < n && key == &k.to_string() => by_number[k] = Some(position),
            _ => {
                errors.push(FieldError::new(
                    pointer_join(&p_at, key),
                    format!(
                        "the states of `P` are the numbers 0 to {}",
                        n.saturating_sub(1)
                    ),
                ));
                return None;
            }
        }
    }
    let ids: Vec<StateObject> = match &input.states {
        Some(states) if states.len() != n => {
            errors.push(FieldError::new(
                pointer_join(at, "states"),
                format!("`P` has {n} states, `states` lists {}", states.len()),
            ));
            return None;
        }
        Some(states) => states
            .iter()
            .map(|s| match s {
                StateInput::Id(id) => StateObject {
                    id: id.clone(),
                    label: None,
                    description: None,
                },
                StateInput::Object(o) => o.clone(),
            })
            .collect(),
        None => (0..n)
            .map(|k| StateObject {
                id: k.to_string(),
                label: None,
                description: None,
            })
            .collect(),
    };
    // The pointer is made only for an error: a table has many entries.
    let number = |value: u64, pointer: &dyn Fn() -> String, errors: &mut Vec<FieldError>| {
        let fits = usize::try_from(value).ok().filter(|&v| v < n);
        if fits.is_none() {
            errors.push(FieldError::new(
                pointer(),
                format!("no state {value}: `P` has {n} states"),
            ));
        }
        fits
    };
    let start = number(input.start, &|| pointer_join(at, "start"), errors)?;
    let mut terminal = vec![false; n];
    let mut rewarded = vec![false; n];
    let mut transitions = 0usize;
    for (key, actions) in &input.p.0 {
        transitions += actions.0.len();
        for (action, entries) in &actions.0 {
            if entries.len() > limits.outcomes {
                errors.push(FieldError::new(
                    pointer_join(&pointer_join(&p_at, key), action),
                    format!(
                        "at most {} outcomes, got {}",
                        limits.outcomes,
                        entries.len()
                    ),
                ));
                return None;
            }
            for (e, entry) in entries.iter().enumerate() {
                let pointer = || {
                    let entry_at = pointer_join(&pointer_join(&p_at, key), action);
                    pointer_join(&pointer_join(&entry_at, e), 1)
                };
                let next = number(entry.1, &pointer, errors)?;
                if entry.3 {
                    terminal[next] = true;
                    rewarded[next] |= entry.2 > 0.0;
                }
            }
        }
    }
    if transitions > limits.transitions {
        errors.push(FieldError::new(
            &p_at,
            format!(
                "at most {} transitions, got {transitions}",
                limits.transitions
            ),
        ));
        return None;
    }
    let goals: Vec<usize> = match &input.goals {
        Some(goals) => {
            let mut result = Vec::with_capacity(goals.len());
            for (i, &g) in goals.iter().enumerate() {
                let pointer = || pointer_join(&pointer_join(at, "goals"), i);
                result.push(number(g, &pointer, errors)?);
            }
            result
        }
        None => (0..n).filter(|&s| rewarded[s]).collect(),
    };
    if goals.is_empty() {
        errors.push(FieldError::new(
            at,
            "no goal: no transition terminates with a reward > 0; give `goals`",
        ));
        return None;
    }
    let mut is_goal = vec![false; n];
    for &g in &goals {
        is_goal[g] = true;
    }
    let mut tabular = Tabular {
        start: ids[start].id.clone(),
        goals: goals.iter().map(|&g| ids[g].id.clone()).collect(),
        ..Tabular::default()
    };
    for (k, state) in ids.iter().enumerate() {
        tabular.states.push((
            state.clone(),
            Place {
                pointer: p_at.clone(),
                line: None,
            },
        ));
        // Transitions out of terminal states (and goals) are ignored.
        if terminal[k] || is_goal[k] {
            continue;
        }
        let position = by_number[k].expect("every number has its key");
        let (key, actions) = &input.p.0[position];
        for (action, entries) in &actions.0 {
            let mut outcomes = Vec::with_capacity(entries.len());
            for entry in entries.iter().filter(|e| e.0 != 0.0) {
                add_outcome(&mut outcomes, &ids[entry.1 as usize].id, entry.0);
            }
            tabular.transitions.push((
                TransitionInput {
                    from: state.id.clone(),
                    action: action.clone(),
                    outcomes: Outcomes(outcomes),
                },
                Place {
                    pointer: pointer_join(&pointer_join(&p_at, key), action),
                    line: None,
                },
            ));
        }
    }
    Some(tabular)
}
