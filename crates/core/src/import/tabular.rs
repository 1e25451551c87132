//! The tabular form another tool's model is read into, with the place
//! each state and transition was declared, and the reading of numbers and
//! outcomes the forms share.

use crate::fields::FieldError;
use crate::input::{StateObject, TransitionInput};

/// Where a piece of an imported model came from: a field of the request,
/// and the line within its text where it is text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Place {
    /// The pointer of the field.
    pub pointer: String,
    /// The 1-based line within the field's text, where it is text.
    pub line: Option<usize>,
}

impl Place {
    /// Line `line` of the text at `pointer`.
    pub fn at(pointer: &str, line: usize) -> Self {
        Place {
            pointer: pointer.to_owned(),
            line: Some(line),
        }
    }

    /// An error here.
    pub fn error(&self, message: impl std::fmt::Display) -> FieldError {
        match self.line {
            Some(line) => FieldError::new(&self.pointer, format!("line {line}: {message}")),
            None => FieldError::new(&self.pointer, message.to_string()),
        }
    }
}

/// A model read from another tool's form, in the tabular form.
#[derive(Debug, Clone, Default)]
pub struct Tabular {
    /// States in the tool's order, with where each was declared.
    pub states: Vec<(StateObject, Place)>,
    /// The start state's id.
    pub start: String,
    /// The goal states' ids.
    pub goals: Vec<String>,
    /// Transitions, with where each was declared.
    pub transitions: Vec<(TransitionInput, Place)>,
}

/// Parses a probability as a tool writes it: a decimal (`0.5`, `1e-3`) or
/// an exact rational (`1/3`).
pub fn probability(text: &str) -> Option<f64> {
    let text = text.trim();
    let value = match text.split_once('/') {
        Some((numerator, denominator)) => {
            let n: f64 = numerator.trim().parse().ok()?;
            let d: f64 = denominator.trim().parse().ok()?;
            (d != 0.0).then(|| n / d)?
        }
        None => text.parse().ok()?,
    };
    value.is_finite().then_some(value)
}

/// Adds `p` to the outcome for `target`, keeping first-seen order: tools
/// may list one next state twice, and they are summed.
pub fn add_outcome(outcomes: &mut Vec<(String, f64)>, target: &str, p: f64) {
    match outcomes.iter_mut().find(|(t, _)| t == target) {
        Some((_, sum)) => *sum += p,
        None => outcomes.push((target.to_owned(), p)),
    }
}

#[cfg(test)]
mod tests {
    use super::probability;

    #[test]
    fn probabilities_as_tools_write_them() {
        assert_eq!(probability("0.5"), Some(0.5));
        assert_eq!(probability(" 1/4 "), Some(0.25));
        assert_eq!(probability("1e-3"), Some(0.001));
        assert_eq!(probability("1/0"), None);
        assert_eq!(probability("x"), None);
        assert_eq!(probability("inf"), None);
    }
}
