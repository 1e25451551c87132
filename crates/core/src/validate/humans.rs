//! A human model over the robot's state space: a grid of the robot's
//! size, or transitions, with any states, start and goals it repeats
//! checked against the robot's.

use super::grid::{parse_grid, reject_tabular_fields};
use super::robot::RobotModel;
use super::states::{parse_goals, parse_states};
use super::transitions::parse_transitions;
use crate::fields::{pointer_join, FieldError, FieldWarning};
use crate::input::ModelInput;
use crate::mdp::Mdp;

/// The human model at `at`, over the robot's state space.
pub(super) fn parse_human(
    input: &ModelInput,
    robot: &RobotModel,
    at: &str,
    errors: &mut Vec<FieldError>,
    warnings: &mut Vec<FieldWarning>,
) -> Option<Mdp> {
    if let Some(grid_input) = &input.grid {
        reject_tabular_fields(input, at, errors);
        let grid_at = pointer_join(at, "grid");
        let Some((rows, cols)) = robot.grid_size else {
            errors.push(FieldError::new(
                grid_at,
                "a grid human model needs a grid robot model",
            ));
            return None;
        };
        let grid = parse_grid(grid_input, &grid_at, errors)?;
        let rows_at = pointer_join(&grid_at, "rows");
        if (grid.rows, grid.cols) != (rows, cols) {
            errors.push(FieldError::new(
                rows_at,
                format!(
                    "the grid is {}x{} but the robot's grid is {rows}x{cols}",
                    grid.rows, grid.cols
                ),
            ));
            return None;
        }
        let mut goals: Vec<u32> = grid.goals.iter().map(|&g| g as u32).collect();
        goals.sort_unstable();
        let mut robot_goals = robot.goals.clone();
        robot_goals.sort_unstable();
        if grid.start as u32 != robot.mdp.start || goals != robot_goals {
            errors.push(FieldError::new(
                rows_at,
                "the `S` and `G` cells must be those of the robot's grid",
            ));
            return None;
        }
        return Some(grid.to_mdp());
    }
    let mut ok = true;
    if let Some(states) = &input.states {
        let states_at = pointer_join(at, "states");
        let mut local = Vec::new();
        match parse_states(states, &states_at, &mut local) {
            Some((given, _)) if local.is_empty() => {
                let mut given: Vec<&str> = given.iter().map(|s| s.id.as_str()).collect();
                let mut expected: Vec<&str> = robot.states.iter().map(|s| s.id.as_str()).collect();
                given.sort_unstable();
                expected.sort_unstable();
                if given != expected {
                    errors.push(FieldError::new(
                        states_at,
                        "a human model's states must be the robot model's states",
                    ));
                    ok = false;
                }
            }
            _ => {
                errors.extend(local);
                ok = false;
            }
        }
    }
    if let Some(start) = &input.start {
        let start_at = pointer_join(at, "start");
        if robot.index.get(start) != Some(&robot.mdp.start) {
            errors.push(FieldError::new(
                start_at,
                "a human model's start must be the robot model's start",
            ));
            ok = false;
        }
    }
    if let Some(goals) = &input.goals {
        let goals_at = pointer_join(at, "goals");
        let mut local = Vec::new();
        match parse_goals(goals, &robot.index, &goals_at, &mut local) {
            Some(mut given) if local.is_empty() => {
                let mut expected = robot.goals.clone();
                given.sort_unstable();
                expected.sort_unstable();
                if given != expected {
                    errors.push(FieldError::new(
                        goals_at,
                        "a human model's goals must be the robot model's goals",
                    ));
                    ok = false;
                }
            }
            _ => {
                errors.extend(local);
                ok = false;
            }
        }
    }
    let Some(transitions) = &input.transitions else {
        errors.push(FieldError::new(
            pointer_join(at, "transitions"),
            "a tabular human model needs `transitions` (or a `grid`)",
        ));
        return None;
    };
    let mdp = parse_transitions(
        transitions,
        &robot.index,
        robot.mdp.start,
        &robot.goals,
        &pointer_join(at, "transitions"),
        errors,
        warnings,
    )?;
    ok.then_some(mdp)
}
