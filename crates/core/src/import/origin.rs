//! Where the parts of an imported model came from, and what validation
//! says about them moved back there: to the field and the line of the text
//! that caused it rather than to fields the client never sent.

use super::tabular::Place;
use crate::fields::{FieldError, FieldWarning};

/// Where the parts of an imported model came from.
#[derive(Debug, Clone)]
pub struct Origin {
    /// The model's pointer (`/robot`, `/humans/2`).
    pub model: String,
    /// The field holding the form (`/robot/drn`).
    pub field: String,
    /// Per state, in order.
    pub states: Vec<(String, Place)>,
    /// Per transition, in order.
    pub transitions: Vec<Place>,
}

impl Origin {
    /// The error validation found at `pointer` (inside this model), moved
    /// to the field and line it came from.
    pub fn relocate(&self, error: FieldError) -> FieldError {
        let Some(rest) = error.pointer.strip_prefix(&self.model) else {
            return error;
        };
        let mut tokens = rest.split('/').skip(1);
        let place = match (
            tokens.next(),
            tokens.next().and_then(|t| t.parse::<usize>().ok()),
        ) {
            (Some("name"), _) => return error,
            (Some("transitions"), Some(j)) => self.transitions.get(j),
            (Some("states"), Some(i)) => self.states.get(i).map(|(_, p)| p),
            _ => None,
        };
        match place {
            Some(place) => place.error(&error.message),
            None => FieldError::new(&self.field, error.message),
        }
    }

    /// A warning validation gave at a field inside this model, moved
    /// likewise.
    pub fn relocate_warning(&self, warning: &FieldWarning) -> FieldWarning {
        let moved = self.relocate(FieldError::new(&warning.pointer, &warning.message));
        FieldWarning::new(moved.pointer, moved.message)
    }

    /// The errors for this human model's states that the robot lacks.
    pub fn foreign_states(&self, is_robot_state: impl Fn(&str) -> bool) -> Vec<FieldError> {
        self.states
            .iter()
            .filter(|(id, _)| !is_robot_state(id))
            .map(|(id, place)| {
                place.error(format!("state {id:?} is not a state of the robot model"))
            })
            .collect()
    }
}

/// The origin of the model a pointer points into, if that model was
/// imported.
pub fn origin_of<'a>(origins: &'a [Option<Origin>], pointer: &str) -> Option<&'a Origin> {
    let index = if pointer.starts_with("/robot") {
        0
    } else {
        let rest = pointer.strip_prefix("/humans/")?;
        let digits = rest.split('/').next()?;
        digits.parse::<usize>().ok()? + 1
    };
    let origin = origins.get(index)?.as_ref()?;
    let after = pointer.strip_prefix(origin.model.as_str())?;
    (after.is_empty() || after.starts_with('/')).then_some(origin)
}
