//! The state space of a tabular model: its states as a front end shows
//! them, their ids to indices, and the goals among them.

use std::collections::HashMap;

use crate::fields::{pointer_join, FieldError};
use crate::input::StateInput;
use crate::sizes::MAX_ID_CHARS;

/// A state as a front end shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateInfo {
    /// The id clients use.
    pub id: String,
    /// Human-readable label, if given (grids always have one).
    pub label: Option<String>,
    /// Longer description, if given.
    pub description: Option<String>,
}

impl StateInfo {
    /// The label, or the id where there is none.
    pub fn display_label(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.id)
    }
}

/// The states in order, and each id's index.
pub(super) type StateSpace = (Vec<StateInfo>, HashMap<String, u32>);

pub(super) fn parse_states(
    inputs: &[StateInput],
    at: &str,
    errors: &mut Vec<FieldError>,
) -> Option<StateSpace> {
    let before = errors.len();
    if inputs.is_empty() {
        errors.push(FieldError::new(at, "at least one state is needed"));
    }
    let mut states = Vec::with_capacity(inputs.len());
    let mut index = HashMap::with_capacity(inputs.len());
    for (i, input) in inputs.iter().enumerate() {
        let (info, id_at) = match input {
            StateInput::Id(id) => (
                StateInfo {
                    id: id.clone(),
                    label: None,
                    description: None,
                },
                pointer_join(at, i),
            ),
            StateInput::Object(o) => (
                StateInfo {
                    id: o.id.clone(),
                    label: o.label.clone(),
                    description: o.description.clone(),
                },
                pointer_join(&pointer_join(at, i), "id"),
            ),
        };
        let chars = info.id.chars().count();
        if chars == 0 || chars > MAX_ID_CHARS {
            errors.push(FieldError::new(
                id_at,
                format!("a state id has 1 to {MAX_ID_CHARS} characters, this one has {chars}"),
            ));
            continue;
        }
        if let Some(&first) = index.get(&info.id) {
            errors.push(FieldError::new(
                id_at,
                format!("duplicate state id {:?}, first at {at}/{first}", info.id),
            ));
            continue;
        }
        index.insert(info.id.clone(), states.len() as u32);
        states.push(info);
    }
    (errors.len() == before).then_some((states, index))
}

pub(super) fn lookup(
    index: &HashMap<String, u32>,
    id: &str,
    at: &str,
    errors: &mut Vec<FieldError>,
) -> Option<u32> {
    match index.get(id) {
        Some(&s) => Some(s),
        None => {
            errors.push(FieldError::new(at, format!("unknown state {id:?}")));
            None
        }
    }
}

pub(super) fn parse_goals(
    goals: &[String],
    index: &HashMap<String, u32>,
    at: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<u32>> {
    let before = errors.len();
    if goals.is_empty() {
        errors.push(FieldError::new(at, "at least one goal is needed"));
    }
    let mut result = Vec::with_capacity(goals.len());
    for (i, id) in goals.iter().enumerate() {
        let goal_at = pointer_join(at, i);
        if let Some(s) = lookup(index, id, &goal_at, errors) {
            if result.contains(&s) {
                errors.push(FieldError::new(goal_at, format!("duplicate goal {id:?}")));
            } else {
                result.push(s);
            }
        }
    }
    (errors.len() == before).then_some(result)
}
