//! PRISM's explicit export (`prism model.prism -exportmodel out.all`):
//! the transitions (`.tra`), the labels (`.lab`) and optionally the
//! states' valuations (`.sta`).

use super::tabular::{add_outcome, probability, Place, Tabular};
use crate::fields::{pointer_join, FieldError};
use crate::input::{Outcomes, PrismInput, StateObject, TransitionInput};
use crate::sizes::SizeLimits;

/// Numbered non-empty lines.
fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
}

fn numbers(line: &str) -> Option<Vec<usize>> {
    line.split_whitespace().map(|t| t.parse().ok()).collect()
}

/// One choice being read: its state, index, action, line and outcomes.
struct Choice {
    state: usize,
    index: usize,
    action: Option<String>,
    line: usize,
    targets: Vec<(usize, f64)>,
}

/// Reads the files within `limits`; errors name the file's field and line.
pub fn read(
    input: &PrismInput,
    goal_label: &str,
    at: &str,
    limits: &SizeLimits,
    errors: &mut Vec<FieldError>,
) -> Option<Tabular> {
    let tra_at = pointer_join(at, "tra");
    let lab_at = pointer_join(at, "lab");
    let sta_at = pointer_join(at, "sta");
    let fail = |errors: &mut Vec<FieldError>, field: &str, line: usize, message: String| {
        errors.push(Place::at(field, line).error(message));
        None
    };
    for (field, text) in [
        (&tra_at, Some(&input.tra)),
        (&lab_at, Some(&input.lab)),
        (&sta_at, input.sta.as_ref()),
    ] {
        if let Some(text) = text.filter(|t| t.len() > limits.import_bytes) {
            errors.push(FieldError::new(
                field,
                format!(
                    "at most {} bytes of text, got {}",
                    limits.import_bytes,
                    text.len()
                ),
            ));
            return None;
        }
    }
    // .tra: `states choices transitions` (MDP) or `states transitions` (DTMC).
    let mut tra = lines(&input.tra);
    let Some((first, header)) = tra.next() else {
        return fail(
            errors,
            &tra_at,
            1,
            "expected the header `states choices transitions`".into(),
        );
    };
    let header = numbers(header).filter(|h| h.len() == 2 || h.len() == 3);
    let Some(header) = header else {
        return fail(
            errors,
            &tra_at,
            first,
            "expected the header `states choices transitions` (MDP) or `states transitions` (DTMC)"
                .into(),
        );
    };
    let is_mdp = header.len() == 3;
    let (n, declared) = (header[0], header[header.len() - 1]);
    if n > limits.states {
        return fail(
            errors,
            &tra_at,
            first,
            format!("at most {} states, the model has {n}", limits.states),
        );
    }
    if is_mdp && header[1] > limits.transitions {
        return fail(
            errors,
            &tra_at,
            first,
            format!(
                "at most {} choices, the model has {}",
                limits.transitions, header[1]
            ),
        );
    }
    let mut choices: Vec<Choice> = Vec::new();
    let mut count = 0usize;
    for (line_number, line) in tra {
        count += 1;
        let tokens: Vec<&str> = line.split_whitespace().collect();
        let columns = if is_mdp { 4 } else { 3 };
        if tokens.len() < columns || tokens.len() > columns + 1 {
            let shape = if is_mdp {
                "`source choice target probability [action]`"
            } else {
                "`source target probability [action]`"
            };
            return fail(
                errors,
                &tra_at,
                line_number,
                format!("expected {shape}, got {line:?}"),
            );
        }
        let parsed = (
            tokens[0].parse::<usize>().ok(),
            if is_mdp {
                tokens[1].parse::<usize>().ok()
            } else {
                Some(0)
            },
            tokens[columns - 2].parse::<usize>().ok(),
            probability(tokens[columns - 1]),
        );
        let (Some(state), Some(index), Some(target), Some(p)) = parsed else {
            return fail(
                errors,
                &tra_at,
                line_number,
                format!("expected numbers, got {line:?}"),
            );
        };
        if state >= n || target >= n {
            return fail(
                errors,
                &tra_at,
                line_number,
                format!(
                    "state {} does not exist: the model has {n} states",
                    state.max(target)
                ),
            );
        }
        let action = tokens.get(columns).copied();
        let same = choices
            .last()
            .is_some_and(|c| c.state == state && c.index == index);
        if !same {
            if choices.len() == limits.transitions {
                return fail(
                    errors,
                    &tra_at,
                    line_number,
                    format!("at most {} choices", limits.transitions),
                );
            }
            choices.push(Choice {
                state,
                index,
                action: action.map(str::to_owned),
                line: line_number,
                targets: Vec::new(),
            });
        }
        let choice = choices.last_mut().expect("just pushed or continued");
        if choice.action.as_deref() != action {
            return fail(
                errors,
                &tra_at,
                line_number,
                format!("choice {index} of state {state} has two action labels"),
            );
        }
        if choice.targets.len() == limits.outcomes {
            return fail(
                errors,
                &tra_at,
                line_number,
                format!("at most {} outcomes per choice", limits.outcomes),
            );
        }
        choice.targets.push((target, p));
    }
    if count != declared {
        return fail(
            errors,
            &tra_at,
            first,
            format!("the header says {declared} transitions, the file has {count}"),
        );
    }
    // .lab: `0="init" 1="deadlock" 2="goal"`, then `state: label label`.
    let mut lab = lines(&input.lab);
    let Some((lab_first, names)) = lab.next() else {
        return fail(
            errors,
            &lab_at,
            1,
            "expected the label names `0=\"init\" 1=\"deadlock\" …`".into(),
        );
    };
    let mut label_names: Vec<(usize, String)> = Vec::new();
    for token in names.split_whitespace() {
        let parsed = token.split_once('=').and_then(|(i, name)| {
            Some((
                i.parse().ok()?,
                name.strip_prefix('"')?.strip_suffix('"')?.to_owned(),
            ))
        });
        let Some(entry) = parsed else {
            return fail(
                errors,
                &lab_at,
                lab_first,
                format!("expected `index=\"name\"`, got {token:?}"),
            );
        };
        label_names.push(entry);
    }
    let mut labels: Vec<Vec<String>> = vec![Vec::new(); n];
    let mut label_lines = vec![0usize; n];
    for (line_number, line) in lab {
        let parsed = line
            .split_once(':')
            .and_then(|(s, rest)| Some((s.trim().parse::<usize>().ok()?, numbers(rest)?)));
        let Some((state, indices)) = parsed.filter(|(s, _)| *s < n) else {
            return fail(
                errors,
                &lab_at,
                line_number,
                format!("expected `state: label label …` for a state below {n}, got {line:?}"),
            );
        };
        for index in indices {
            let Some((_, name)) = label_names.iter().find(|(i, _)| *i == index) else {
                return fail(
                    errors,
                    &lab_at,
                    line_number,
                    format!("label {index} is not named on line {lab_first}"),
                );
            };
            labels[state].push(name.clone());
        }
        label_lines[state] = line_number;
    }
    // .sta: `(x,y)`, then `state:(1,0)`: the valuation is the id.
    let mut ids: Vec<String> = (0..n).map(|s| format!("s{s}")).collect();
    let mut id_lines: Vec<Option<usize>> = vec![None; n];
    if let Some(sta) = &input.sta {
        let mut sta_lines = lines(sta);
        if sta_lines.next().is_none() {
            return fail(
                errors,
                &sta_at,
                1,
                "expected the variable names `(x,y,…)`".into(),
            );
        }
        for (line_number, line) in sta_lines {
            let parsed = line
                .split_once(':')
                .and_then(|(s, v)| Some((s.trim().parse::<usize>().ok()?, v.trim())));
            let Some((state, valuation)) =
                parsed.filter(|(s, v)| *s < n && v.starts_with('(') && v.ends_with(')'))
            else {
                return fail(
                    errors,
                    &sta_at,
                    line_number,
                    format!("expected `state:(values)` for a state below {n}, got {line:?}"),
                );
            };
            ids[state] = valuation.to_owned();
            id_lines[state] = Some(line_number);
        }
    }
    let mut tabular = Tabular::default();
    let mut start = None;
    for s in 0..n {
        if labels[s].iter().any(|l| l == "init") {
            if start.is_some() {
                return fail(
                    errors,
                    &lab_at,
                    label_lines[s],
                    "a second `init` state: the model needs one start".into(),
                );
            }
            start = Some(ids[s].clone());
        }
        if labels[s].iter().any(|l| l == goal_label) {
            tabular.goals.push(ids[s].clone());
        }
        let description: Vec<&str> = labels[s]
            .iter()
            .map(String::as_str)
            .filter(|l| *l != "init" && *l != "deadlock")
            .collect();
        let place = match id_lines[s] {
            Some(line) => Place::at(&sta_at, line),
            None => Place {
                pointer: tra_at.clone(),
                line: None,
            },
        };
        tabular.states.push((
            StateObject {
                id: ids[s].clone(),
                label: None,
                description: (!description.is_empty()).then(|| description.join(" ")),
            },
            place,
        ));
    }
    let Some(start) = start else {
        errors.push(FieldError::new(&lab_at, "no state is labelled `init`"));
        return None;
    };
    if tabular.goals.is_empty() {
        errors.push(FieldError::new(
            &lab_at,
            format!("no state carries the goal label {goal_label:?}"),
        ));
        return None;
    }
    tabular.start = start;
    let goal_ids: std::collections::HashSet<&String> = tabular.goals.iter().collect();
    for choice in &choices {
        let from = &ids[choice.state];
        if goal_ids.contains(from) {
            continue; // Goals are absorbing.
        }
        let mut outcomes = Vec::with_capacity(choice.targets.len());
        for &(target, p) in &choice.targets {
            add_outcome(&mut outcomes, &ids[target], p);
        }
        let action = match (&choice.action, is_mdp) {
            (_, false) => "step".to_owned(),
            (Some(action), true) => action.clone(),
            (None, true) => choice.index.to_string(),
        };
        tabular.transitions.push((
            TransitionInput {
                from: from.clone(),
                action,
                outcomes: Outcomes(outcomes),
            },
            Place::at(&tra_at, choice.line),
        ));
    }
    Some(tabular)
}
