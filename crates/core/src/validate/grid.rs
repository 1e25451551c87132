//! A model in the grid form: its slip probabilities checked, its rows
//! parsed by [`crate::grid`], and no tabular field beside it.

use crate::fields::{pointer_join, FieldError};
use crate::grid::Grid;
use crate::input::{GridInput, ModelInput};

/// A grid model's tabular fields, each an error.
pub(super) fn reject_tabular_fields(input: &ModelInput, at: &str, errors: &mut Vec<FieldError>) {
    let present = [
        ("states", input.states.is_some()),
        ("start", input.start.is_some()),
        ("goals", input.goals.is_some()),
        ("transitions", input.transitions.is_some()),
    ];
    for (field, is_present) in present {
        if is_present {
            errors.push(FieldError::new(
                pointer_join(at, field),
                format!("a grid model takes no `{field}`: the grid defines it"),
            ));
        }
    }
}

/// The grid at `at`, or its errors.
pub(super) fn parse_grid(
    input: &GridInput,
    at: &str,
    errors: &mut Vec<FieldError>,
) -> Option<Grid> {
    let mut valid = true;
    let mut probability = |value: Option<f64>, default: f64, field: &str| {
        let value = value.unwrap_or(default);
        if !(0.0..=1.0).contains(&value) {
            errors.push(FieldError::new(
                pointer_join(at, field),
                format!("must be a probability in [0, 1], got {value}"),
            ));
            valid = false;
        }
        value
    };
    let slip = probability(input.slip, 0.0, "slip");
    let puddle_slip = probability(input.puddle_slip, 0.5, "puddle_slip");
    let rows_at = pointer_join(at, "rows");
    match Grid::parse(&input.rows, slip, puddle_slip) {
        Ok(grid) if valid => Some(grid),
        Ok(_) => None,
        Err(grid_errors) => {
            for e in grid_errors {
                let pointer = match e.row {
                    Some(r) => pointer_join(&rows_at, r),
                    None => rows_at.clone(),
                };
                errors.push(FieldError::new(pointer, e.message));
            }
            None
        }
    }
}
