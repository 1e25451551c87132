//! Storm's DRN (`--exportbuild model.drn`, `stormpy.io.export_to_drn`):
//! one pass over the lines, nothing copied but the ids and numbers.

use super::tabular::{add_outcome, probability, Place, Tabular};
use crate::fields::FieldError;
use crate::input::{Outcomes, StateObject, TransitionInput};
use crate::sizes::SizeLimits;

/// The action of a DTMC's states (docs/api.md, Models).
const DTMC_ACTION: &str = "step";

/// A choice as read: its action name, its line, and its targets (state
/// indices) with probabilities.
type Choice = (String, usize, Vec<(usize, f64)>);

struct State {
    labels: Vec<String>,
    valuation: Option<String>,
    line: usize,
    choices: Vec<Choice>,
}

/// What the header says.
#[derive(Default)]
struct Header {
    is_dtmc: Option<bool>,
    states: Option<usize>,
}

/// Collapses each run of white space to one space (`x=1\t& y=2` is
/// `x=1 & y=2`).
fn collapse_white_space(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Drops a bracketed annotation (`[1.5]`, `[0, 2]`: rewards) from a token
/// stream's start.
fn skip_brackets(rest: &str) -> Option<&str> {
    let rest = rest.trim_start();
    if let Some(inner) = rest.strip_prefix('[') {
        let close = inner.find(']')?;
        Some(&inner[close + 1..])
    } else {
        Some(rest)
    }
}

/// Reads a DRN text within `limits`; errors name `at` and the line.
pub fn read(
    text: &str,
    goal_label: &str,
    at: &str,
    limits: &SizeLimits,
    errors: &mut Vec<FieldError>,
) -> Option<Tabular> {
    let fail = |errors: &mut Vec<FieldError>, line: usize, message: String| {
        errors.push(Place::at(at, line).error(message));
        None
    };
    if text.len() > limits.import_bytes {
        errors.push(FieldError::new(
            at,
            format!(
                "at most {} bytes of text, got {}",
                limits.import_bytes,
                text.len()
            ),
        ));
        return None;
    }
    let mut header = Header::default();
    let mut in_model = false;
    let mut expecting: Option<&str> = None;
    let mut states: Vec<State> = Vec::new();
    let mut choices = 0usize;
    let mut last_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        last_line = n;
        let line = raw.trim();
        if !in_model {
            if line.is_empty() || line.starts_with("//") {
                continue;
            }
            if let Some(directive) = expecting.take() {
                if !line.starts_with('@') {
                    let Ok(count) = line.parse::<usize>() else {
                        return fail(
                            errors,
                            n,
                            format!("expected the number after {directive}, got {line:?}"),
                        );
                    };
                    if directive == "@nr_states" {
                        if count > limits.states {
                            return fail(
                                errors,
                                n,
                                format!("at most {} states, the model has {count}", limits.states),
                            );
                        }
                        header.states = Some(count);
                    } else if count > limits.transitions {
                        return fail(
                            errors,
                            n,
                            format!(
                                "at most {} choices, the model has {count}",
                                limits.transitions
                            ),
                        );
                    }
                    continue;
                }
            }
            if let Some(kind) = line.strip_prefix("@type:") {
                header.is_dtmc = match kind.trim() {
                    "MDP" => Some(false),
                    "DTMC" => Some(true),
                    other => {
                        return fail(
                            errors,
                            n,
                            format!("expected @type MDP or DTMC, got {other:?}"),
                        )
                    }
                };
            } else if let Some(kind) = line.strip_prefix("@value_type:") {
                if !matches!(kind.trim(), "double" | "rational") {
                    return fail(
                        errors,
                        n,
                        format!(
                            "expected @value_type double or rational, got {:?}",
                            kind.trim()
                        ),
                    );
                }
            } else if line == "@nr_states" || line == "@nr_choices" {
                expecting = Some(if line == "@nr_states" {
                    "@nr_states"
                } else {
                    "@nr_choices"
                });
            } else if line == "@model" {
                if header.is_dtmc.is_none() {
                    return fail(errors, n, "expected @type before @model".into());
                }
                in_model = true;
            }
            // Other directives (@parameters, @reward_models, @placeholders)
            // and their values are ignored.
            continue;
        }
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("state ") {
            let mut tokens = rest.trim_start().splitn(2, char::is_whitespace);
            let index = tokens.next().and_then(|t| t.parse::<usize>().ok());
            if index != Some(states.len()) {
                return fail(errors, n, format!("expected `state {}`", states.len()));
            }
            if states.len() == limits.states || header.states.is_some_and(|s| states.len() >= s) {
                return fail(
                    errors,
                    n,
                    format!(
                        "more states than the {} declared or allowed",
                        header.states.unwrap_or(limits.states)
                    ),
                );
            }
            let Some(labels) = skip_brackets(tokens.next().unwrap_or("")) else {
                return fail(errors, n, "expected `]` after the state's rewards".into());
            };
            states.push(State {
                labels: labels.split_whitespace().map(str::to_owned).collect(),
                valuation: None,
                line: n,
                choices: Vec::new(),
            });
        } else if let Some(comment) = line.strip_prefix("//") {
            // A valuation follows its state line directly.
            if let Some(state) = states
                .last_mut()
                .filter(|s| s.choices.is_empty() && s.valuation.is_none())
            {
                if let Some(inner) = comment.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
                    state.valuation = Some(collapse_white_space(inner));
                }
            }
        } else if let Some(rest) = line.strip_prefix("action") {
            let Some(state) = states.last_mut() else {
                return fail(errors, n, "expected a `state` line before an action".into());
            };
            choices += 1;
            if choices > limits.transitions {
                return fail(errors, n, format!("at most {} choices", limits.transitions));
            }
            let rest = rest.trim();
            let name = match rest.find('[') {
                Some(bracket) => rest[..bracket].trim(),
                None => rest,
            };
            let name = if name.is_empty() || name == "__NOLABEL__" {
                state.choices.len().to_string()
            } else {
                name.to_owned()
            };
            state.choices.push((name, n, Vec::new()));
        } else {
            let Some((_, _, targets)) = states.last_mut().and_then(|s| s.choices.last_mut()) else {
                return fail(
                    errors,
                    n,
                    format!("expected `state`, `action` or `target : probability`, got {line:?}"),
                );
            };
            let parsed = line
                .split_once(':')
                .and_then(|(t, p)| Some((t.trim().parse::<usize>().ok()?, probability(p)?)));
            let Some((target, p)) = parsed else {
                return fail(
                    errors,
                    n,
                    format!("expected `target : probability`, got {line:?}"),
                );
            };
            if targets.len() == limits.outcomes {
                return fail(
                    errors,
                    n,
                    format!("at most {} outcomes per choice", limits.outcomes),
                );
            }
            targets.push((target, p));
        }
    }
    if !in_model {
        return fail(
            errors,
            last_line.max(1),
            "expected `@model` and the states after it".into(),
        );
    }
    if let Some(declared) = header.states.filter(|&d| d != states.len()) {
        return fail(
            errors,
            last_line,
            format!(
                "@nr_states says {declared} states, the model has {}",
                states.len()
            ),
        );
    }
    if states.is_empty() {
        return fail(errors, last_line, "expected at least one `state`".into());
    }
    let is_dtmc = header.is_dtmc == Some(true);
    let ids: Vec<String> = states
        .iter()
        .enumerate()
        .map(|(i, s)| s.valuation.clone().unwrap_or_else(|| format!("s{i}")))
        .collect();
    let mut start = None;
    let mut goals = Vec::new();
    let mut tabular = Tabular::default();
    for (i, state) in states.iter().enumerate() {
        if state.labels.iter().any(|l| l == "init") {
            if start.is_some() {
                return fail(
                    errors,
                    state.line,
                    "a second `init` state: the model needs one start".into(),
                );
            }
            start = Some(ids[i].clone());
        }
        let is_goal = state.labels.iter().any(|l| l == goal_label);
        if is_goal {
            goals.push(ids[i].clone());
        }
        let description: Vec<&str> = state
            .labels
            .iter()
            .map(String::as_str)
            .filter(|l| *l != "init" && *l != "deadlock")
            .collect();
        tabular.states.push((
            StateObject {
                id: ids[i].clone(),
                label: None,
                description: (!description.is_empty()).then(|| description.join(" ")),
            },
            Place::at(at, state.line),
        ));
        if is_goal {
            continue; // Storm gives every state a choice; goals are absorbing.
        }
        if is_dtmc && state.choices.len() > 1 {
            return fail(
                errors,
                state.choices[1].1,
                "a DTMC state has one choice".into(),
            );
        }
        for (name, line, targets) in &state.choices {
            let mut outcomes = Vec::with_capacity(targets.len());
            for &(target, p) in targets {
                let Some(id) = ids.get(target) else {
                    return fail(
                        errors,
                        *line,
                        format!(
                            "the choice goes to state {target}, but the model has {} states",
                            ids.len()
                        ),
                    );
                };
                add_outcome(&mut outcomes, id, p);
            }
            let action = if is_dtmc {
                DTMC_ACTION.to_owned()
            } else {
                name.clone()
            };
            tabular.transitions.push((
                TransitionInput {
                    from: ids[i].clone(),
                    action,
                    outcomes: Outcomes(outcomes),
                },
                Place::at(at, *line),
            ));
        }
    }
    let Some(start) = start else {
        errors.push(FieldError::new(at, "no state is labelled `init`"));
        return None;
    };
    if goals.is_empty() {
        errors.push(FieldError::new(
            at,
            format!("no state carries the goal label {goal_label:?}"),
        ));
        return None;
    }
    tabular.start = start;
    tabular.goals = goals;
    Some(tabular)
}
