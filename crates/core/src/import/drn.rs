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

/// The text's lines, trimmed and numbered from 1, remembering the number
/// of the last one read (where an error about the end points).
struct Numbered<'a> {
    lines: std::str::Lines<'a>,
    last: usize,
}

impl<'a> Iterator for Numbered<'a> {
    type Item = (usize, &'a str);

    fn next(&mut self) -> Option<Self::Item> {
        let line = self.lines.next()?;
        self.last += 1;
        Some((self.last, line.trim()))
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
    let tabular = || -> Result<Tabular, FieldError> {
        if text.len() > limits.import_bytes {
            let message = format!(
                "at most {} bytes of text, got {}",
                limits.import_bytes,
                text.len()
            );
            return Err(FieldError::new(at, message));
        }
        let mut lines = Numbered {
            lines: text.lines(),
            last: 0,
        };
        let header = read_header(&mut lines, limits).map_err(|(n, m)| error_at(at, n, m))?;
        let states =
            read_states(&mut lines, &header, limits).map_err(|(n, m)| error_at(at, n, m))?;
        assemble(&states, header.is_dtmc == Some(true), goal_label, at)
    };
    tabular().map_err(|e| errors.push(e)).ok()
}

/// An error at `line` of the text at `at`.
fn error_at(at: &str, line: usize, message: impl std::fmt::Display) -> FieldError {
    Place::at(at, line).error(message)
}

/// A line's number and what is wrong there.
type LineError = (usize, String);

/// The directives up to `@model`: the type, and the declared counts
/// within `limits`. Other directives (`@parameters`, `@reward_models`,
/// `@placeholders`) and their values are skipped.
fn read_header(lines: &mut Numbered<'_>, limits: &SizeLimits) -> Result<Header, LineError> {
    let mut header = Header::default();
    let mut expecting: Option<&str> = None;
    for (n, line) in lines.by_ref() {
        if line.is_empty() || line.starts_with("//") {
            continue;
        }
        if let Some(directive) = expecting.take() {
            if !line.starts_with('@') {
                let Ok(count) = line.parse::<usize>() else {
                    return Err((
                        n,
                        format!("expected the number after {directive}, got {line:?}"),
                    ));
                };
                if directive == "@nr_states" {
                    if count > limits.states {
                        let message =
                            format!("at most {} states, the model has {count}", limits.states);
                        return Err((n, message));
                    }
                    header.states = Some(count);
                } else if count > limits.transitions {
                    let message = format!(
                        "at most {} choices, the model has {count}",
                        limits.transitions
                    );
                    return Err((n, message));
                }
                continue;
            }
        }
        if let Some(kind) = line.strip_prefix("@type:") {
            header.is_dtmc = match kind.trim() {
                "MDP" => Some(false),
                "DTMC" => Some(true),
                other => return Err((n, format!("expected @type MDP or DTMC, got {other:?}"))),
            };
        } else if let Some(kind) = line.strip_prefix("@value_type:") {
            if !matches!(kind.trim(), "double" | "rational") {
                let message = format!(
                    "expected @value_type double or rational, got {:?}",
                    kind.trim()
                );
                return Err((n, message));
            }
        } else if line == "@nr_states" || line == "@nr_choices" {
            expecting = Some(if line == "@nr_states" {
                "@nr_states"
            } else {
                "@nr_choices"
            });
        } else if line == "@model" {
            if header.is_dtmc.is_none() {
                return Err((n, "expected @type before @model".into()));
            }
            return Ok(header);
        }
    }
    Err((
        lines.last.max(1),
        "expected `@model` and the states after it".into(),
    ))
}

/// The states after `@model`, each with its labels, valuation and choices,
/// as many as the header declared.
fn read_states(
    lines: &mut Numbered<'_>,
    header: &Header,
    limits: &SizeLimits,
) -> Result<Vec<State>, LineError> {
    let mut states: Vec<State> = Vec::new();
    let mut choices = 0usize;
    for (n, line) in lines.by_ref() {
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("state ") {
            states.push(state_line(rest, n, states.len(), header, limits)?);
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
                return Err((n, "expected a `state` line before an action".into()));
            };
            choices += 1;
            if choices > limits.transitions {
                return Err((n, format!("at most {} choices", limits.transitions)));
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
                let message =
                    format!("expected `state`, `action` or `target : probability`, got {line:?}");
                return Err((n, message));
            };
            targets.push(target_line(line, targets.len(), limits).map_err(|m| (n, m))?);
        }
    }
    let last = lines.last;
    if let Some(declared) = header.states.filter(|&d| d != states.len()) {
        let message = format!(
            "@nr_states says {declared} states, the model has {}",
            states.len()
        );
        return Err((last, message));
    }
    if states.is_empty() {
        return Err((last, "expected at least one `state`".into()));
    }
    Ok(states)
}

/// `state <index> [rewards] labels…`, the `index`-th state, at line `n`.
fn state_line(
    rest: &str,
    n: usize,
    index: usize,
    header: &Header,
    limits: &SizeLimits,
) -> Result<State, LineError> {
    let mut tokens = rest.trim_start().splitn(2, char::is_whitespace);
    if tokens.next().and_then(|t| t.parse::<usize>().ok()) != Some(index) {
        return Err((n, format!("expected `state {index}`")));
    }
    if index == limits.states || header.states.is_some_and(|s| index >= s) {
        let message = format!(
            "more states than the {} declared or allowed",
            header.states.unwrap_or(limits.states)
        );
        return Err((n, message));
    }
    let Some(labels) = skip_brackets(tokens.next().unwrap_or("")) else {
        return Err((n, "expected `]` after the state's rewards".into()));
    };
    Ok(State {
        labels: labels.split_whitespace().map(str::to_owned).collect(),
        valuation: None,
        line: n,
        choices: Vec::new(),
    })
}

/// `target : probability`, the outcome after `outcomes` others of its choice.
fn target_line(line: &str, outcomes: usize, limits: &SizeLimits) -> Result<(usize, f64), String> {
    let parsed = line
        .split_once(':')
        .and_then(|(t, p)| Some((t.trim().parse::<usize>().ok()?, probability(p)?)));
    let Some(outcome) = parsed else {
        return Err(format!("expected `target : probability`, got {line:?}"));
    };
    if outcomes == limits.outcomes {
        return Err(format!("at most {} outcomes per choice", limits.outcomes));
    }
    Ok(outcome)
}

/// The tabular model: states with their descriptions (their labels but
/// `init` and `deadlock`), the one start, the goals (absorbing: Storm
/// gives every state a choice) and the other states' choices.
fn assemble(
    states: &[State],
    is_dtmc: bool,
    goal_label: &str,
    at: &str,
) -> Result<Tabular, FieldError> {
    let ids: Vec<String> = states
        .iter()
        .enumerate()
        .map(|(i, s)| s.valuation.clone().unwrap_or_else(|| format!("s{i}")))
        .collect();
    let mut start = None;
    let mut tabular = Tabular::default();
    for (state, id) in states.iter().zip(&ids) {
        if state.labels.iter().any(|l| l == "init") {
            if start.is_some() {
                let message = "a second `init` state: the model needs one start";
                return Err(error_at(at, state.line, message));
            }
            start = Some(id.clone());
        }
        let is_goal = state.labels.iter().any(|l| l == goal_label);
        if is_goal {
            tabular.goals.push(id.clone());
        }
        let description: Vec<&str> = state
            .labels
            .iter()
            .map(String::as_str)
            .filter(|l| *l != "init" && *l != "deadlock")
            .collect();
        tabular.states.push((
            StateObject {
                id: id.clone(),
                label: None,
                description: (!description.is_empty()).then(|| description.join(" ")),
            },
            Place::at(at, state.line),
        ));
        if is_goal {
            continue;
        }
        if is_dtmc && state.choices.len() > 1 {
            return Err(error_at(
                at,
                state.choices[1].1,
                "a DTMC state has one choice",
            ));
        }
        for (name, line, targets) in &state.choices {
            let mut outcomes = Vec::with_capacity(targets.len());
            for &(target, p) in targets {
                let Some(target_id) = ids.get(target) else {
                    let message = format!(
                        "the choice goes to state {target}, but the model has {} states",
                        ids.len()
                    );
                    return Err(error_at(at, *line, message));
                };
                add_outcome(&mut outcomes, target_id, p);
            }
            let action = if is_dtmc {
                DTMC_ACTION.to_owned()
            } else {
                name.clone()
            };
            tabular.transitions.push((
                TransitionInput {
                    from: id.clone(),
                    action,
                    outcomes: Outcomes(outcomes),
                },
                Place::at(at, *line),
            ));
        }
    }
    let Some(start) = start else {
        return Err(FieldError::new(at, "no state is labelled `init`"));
    };
    if tabular.goals.is_empty() {
        let message = format!("no state carries the goal label {goal_label:?}");
        return Err(FieldError::new(at, message));
    }
    tabular.start = start;
    Ok(tabular)
}
