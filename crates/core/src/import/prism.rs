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

/// The transitions file, read: how many states, whether it is an MDP (a
/// DTMC has one choice per state), and its choices in file order.
struct Transitions {
    states: usize,
    is_mdp: bool,
    choices: Vec<Choice>,
}

/// The labels file, read: each state's labels and the line that gave them.
struct Labels {
    of_state: Vec<Vec<String>>,
    lines: Vec<usize>,
}

/// The states' ids (their valuations where `.sta` gives them) and the
/// `.sta` line of each.
struct Ids {
    of_state: Vec<String>,
    lines: Vec<Option<usize>>,
}

impl Ids {
    /// `s0`, `s1`, …: the ids of states `.sta` does not name.
    fn numbered(n: usize) -> Ids {
        Ids {
            of_state: (0..n).map(|s| format!("s{s}")).collect(),
            lines: vec![None; n],
        }
    }
}

/// The three files' fields.
struct Fields {
    tra: String,
    lab: String,
    sta: String,
}

/// An error at `line` of the text at `field`.
fn error_at(field: &str, line: usize, message: impl std::fmt::Display) -> FieldError {
    Place::at(field, line).error(message)
}

/// Reads the files within `limits`; errors name the file's field and line.
pub fn read(
    input: &PrismInput,
    goal_label: &str,
    at: &str,
    limits: &SizeLimits,
    errors: &mut Vec<FieldError>,
) -> Option<Tabular> {
    let fields = Fields {
        tra: pointer_join(at, "tra"),
        lab: pointer_join(at, "lab"),
        sta: pointer_join(at, "sta"),
    };
    let tabular = || -> Result<Tabular, FieldError> {
        check_sizes(input, &fields, limits)?;
        let transitions = read_tra(&input.tra, &fields.tra, limits)?;
        let labels = read_lab(&input.lab, &fields.lab, transitions.states)?;
        let ids = match &input.sta {
            Some(sta) => read_sta(sta, &fields.sta, transitions.states)?,
            None => Ids::numbered(transitions.states),
        };
        assemble(&transitions, &labels, &ids, goal_label, &fields)
    };
    tabular().map_err(|e| errors.push(e)).ok()
}

/// Each file within the bytes an import may have.
fn check_sizes(input: &PrismInput, fields: &Fields, limits: &SizeLimits) -> Result<(), FieldError> {
    for (field, text) in [
        (&fields.tra, Some(&input.tra)),
        (&fields.lab, Some(&input.lab)),
        (&fields.sta, input.sta.as_ref()),
    ] {
        if let Some(text) = text.filter(|t| t.len() > limits.import_bytes) {
            let message = format!(
                "at most {} bytes of text, got {}",
                limits.import_bytes,
                text.len()
            );
            return Err(FieldError::new(field, message));
        }
    }
    Ok(())
}

/// `.tra`: `states choices transitions` (MDP) or `states transitions`
/// (DTMC), then one line per transition.
fn read_tra(text: &str, field: &str, limits: &SizeLimits) -> Result<Transitions, FieldError> {
    let mut tra = lines(text);
    let Some((first, header)) = tra.next() else {
        return Err(error_at(
            field,
            1,
            "expected the header `states choices transitions`",
        ));
    };
    let header = numbers(header).filter(|h| h.len() == 2 || h.len() == 3);
    let Some(header) = header else {
        return Err(error_at(
            field,
            first,
            "expected the header `states choices transitions` (MDP) or `states transitions` (DTMC)",
        ));
    };
    let is_mdp = header.len() == 3;
    let (n, declared) = (header[0], header[header.len() - 1]);
    if n > limits.states {
        let message = format!("at most {} states, the model has {n}", limits.states);
        return Err(error_at(field, first, message));
    }
    if is_mdp && header[1] > limits.transitions {
        let message = format!(
            "at most {} choices, the model has {}",
            limits.transitions, header[1]
        );
        return Err(error_at(field, first, message));
    }
    let mut choices: Vec<Choice> = Vec::new();
    let mut count = 0usize;
    for (line_number, line) in tra {
        count += 1;
        let (state, index, target, p, action) = transition_line(line, is_mdp, n)
            .map_err(|message| error_at(field, line_number, message))?;
        let same = choices
            .last()
            .is_some_and(|c| c.state == state && c.index == index);
        if !same {
            if choices.len() == limits.transitions {
                let message = format!("at most {} choices", limits.transitions);
                return Err(error_at(field, line_number, message));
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
            let message = format!("choice {index} of state {state} has two action labels");
            return Err(error_at(field, line_number, message));
        }
        if choice.targets.len() == limits.outcomes {
            let message = format!("at most {} outcomes per choice", limits.outcomes);
            return Err(error_at(field, line_number, message));
        }
        choice.targets.push((target, p));
    }
    if count != declared {
        let message = format!("the header says {declared} transitions, the file has {count}");
        return Err(error_at(field, first, message));
    }
    Ok(Transitions {
        states: n,
        is_mdp,
        choices,
    })
}

/// One transition line of a model with `n` states: source, choice index
/// (0 in a DTMC), target, probability and the action label if any.
fn transition_line(
    line: &str,
    is_mdp: bool,
    n: usize,
) -> Result<(usize, usize, usize, f64, Option<&str>), String> {
    let tokens: Vec<&str> = line.split_whitespace().collect();
    let columns = if is_mdp { 4 } else { 3 };
    if tokens.len() < columns || tokens.len() > columns + 1 {
        let shape = if is_mdp {
            "`source choice target probability [action]`"
        } else {
            "`source target probability [action]`"
        };
        return Err(format!("expected {shape}, got {line:?}"));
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
        return Err(format!("expected numbers, got {line:?}"));
    };
    if state >= n || target >= n {
        return Err(format!(
            "state {} does not exist: the model has {n} states",
            state.max(target)
        ));
    }
    Ok((state, index, target, p, tokens.get(columns).copied()))
}

/// `.lab`: `0="init" 1="deadlock" 2="goal"`, then `state: label label`.
fn read_lab(text: &str, field: &str, n: usize) -> Result<Labels, FieldError> {
    let mut lab = lines(text);
    let Some((lab_first, names)) = lab.next() else {
        return Err(error_at(
            field,
            1,
            "expected the label names `0=\"init\" 1=\"deadlock\" …`",
        ));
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
            let message = format!("expected `index=\"name\"`, got {token:?}");
            return Err(error_at(field, lab_first, message));
        };
        label_names.push(entry);
    }
    let mut labels = Labels {
        of_state: vec![Vec::new(); n],
        lines: vec![0usize; n],
    };
    for (line_number, line) in lab {
        let parsed = line
            .split_once(':')
            .and_then(|(s, rest)| Some((s.trim().parse::<usize>().ok()?, numbers(rest)?)));
        let Some((state, indices)) = parsed.filter(|(s, _)| *s < n) else {
            let message =
                format!("expected `state: label label …` for a state below {n}, got {line:?}");
            return Err(error_at(field, line_number, message));
        };
        for index in indices {
            let Some((_, name)) = label_names.iter().find(|(i, _)| *i == index) else {
                let message = format!("label {index} is not named on line {lab_first}");
                return Err(error_at(field, line_number, message));
            };
            labels.of_state[state].push(name.clone());
        }
        labels.lines[state] = line_number;
    }
    Ok(labels)
}

/// `.sta`: `(x,y)`, then `state:(1,0)`: the valuation is the id.
fn read_sta(text: &str, field: &str, n: usize) -> Result<Ids, FieldError> {
    let mut ids = Ids::numbered(n);
    let mut sta_lines = lines(text);
    if sta_lines.next().is_none() {
        return Err(error_at(field, 1, "expected the variable names `(x,y,…)`"));
    }
    for (line_number, line) in sta_lines {
        let parsed = line
            .split_once(':')
            .and_then(|(s, v)| Some((s.trim().parse::<usize>().ok()?, v.trim())));
        let Some((state, valuation)) =
            parsed.filter(|(s, v)| *s < n && v.starts_with('(') && v.ends_with(')'))
        else {
            let message = format!("expected `state:(values)` for a state below {n}, got {line:?}");
            return Err(error_at(field, line_number, message));
        };
        ids.of_state[state] = valuation.to_owned();
        ids.lines[state] = Some(line_number);
    }
    Ok(ids)
}

/// The tabular model: states with their descriptions (their labels but
/// `init` and `deadlock`), the one start, the goals (absorbing) and the
/// choices as transitions.
fn assemble(
    transitions: &Transitions,
    labels: &Labels,
    ids: &Ids,
    goal_label: &str,
    fields: &Fields,
) -> Result<Tabular, FieldError> {
    let mut tabular = Tabular::default();
    let mut start = None;
    for s in 0..transitions.states {
        let labels_of = &labels.of_state[s];
        let id = &ids.of_state[s];
        if labels_of.iter().any(|l| l == "init") {
            if start.is_some() {
                let message = "a second `init` state: the model needs one start";
                return Err(error_at(&fields.lab, labels.lines[s], message));
            }
            start = Some(id.clone());
        }
        if labels_of.iter().any(|l| l == goal_label) {
            tabular.goals.push(id.clone());
        }
        let description: Vec<&str> = labels_of
            .iter()
            .map(String::as_str)
            .filter(|l| *l != "init" && *l != "deadlock")
            .collect();
        let place = match ids.lines[s] {
            Some(line) => Place::at(&fields.sta, line),
            None => Place {
                pointer: fields.tra.clone(),
                line: None,
            },
        };
        tabular.states.push((
            StateObject {
                id: id.clone(),
                label: None,
                description: (!description.is_empty()).then(|| description.join(" ")),
            },
            place,
        ));
    }
    let Some(start) = start else {
        return Err(FieldError::new(&fields.lab, "no state is labelled `init`"));
    };
    if tabular.goals.is_empty() {
        let message = format!("no state carries the goal label {goal_label:?}");
        return Err(FieldError::new(&fields.lab, message));
    }
    tabular.start = start;
    let goal_ids: std::collections::HashSet<&String> = tabular.goals.iter().collect();
    for choice in &transitions.choices {
        let from = &ids.of_state[choice.state];
        if goal_ids.contains(from) {
            continue; // Goals are absorbing.
        }
        let mut outcomes = Vec::with_capacity(choice.targets.len());
        for &(target, p) in &choice.targets {
            add_outcome(&mut outcomes, &ids.of_state[target], p);
        }
        let action = match (&choice.action, transitions.is_mdp) {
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
            Place::at(&fields.tra, choice.line),
        ));
    }
    Ok(tabular)
}
