//! The robot model, which defines the state space every human model
//! shares: a grid, or tabular states, start, goals and transitions.

use std::collections::HashMap;

use super::grid::{parse_grid, reject_tabular_fields};
use super::states::{lookup, parse_goals, parse_states, StateInfo};
use super::transitions::parse_transitions;
use crate::fields::{pointer_join, FieldError, FieldWarning};
use crate::input::ModelInput;
use crate::mdp::Mdp;

/// The robot model with the state space it defines.
pub(super) struct RobotModel {
    pub(super) states: Vec<StateInfo>,
    pub(super) index: HashMap<String, u32>,
    pub(super) goals: Vec<u32>,
    pub(super) mdp: Mdp,
    pub(super) grid_size: Option<(usize, usize)>,
}

/// The robot model at `/robot`.
pub(super) fn parse_robot(
    input: &ModelInput,
    errors: &mut Vec<FieldError>,
    warnings: &mut Vec<FieldWarning>,
) -> Option<RobotModel> {
    let at = "/robot";
    if let Some(grid) = &input.grid {
        reject_tabular_fields(input, at, errors);
        let grid = parse_grid(grid, &pointer_join(at, "grid"), errors)?;
        let states: Vec<StateInfo> = (0..grid.rows * grid.cols)
            .map(|cell| StateInfo {
                id: grid.state_id(cell),
                label: Some(grid.state_label(cell)),
                description: None,
            })
            .collect();
        let index = states
            .iter()
            .enumerate()
            .map(|(i, s)| (s.id.clone(), i as u32))
            .collect();
        let goals = grid.goals.iter().map(|&g| g as u32).collect();
        return Some(RobotModel {
            states,
            index,
            goals,
            mdp: grid.to_mdp(),
            grid_size: Some((grid.rows, grid.cols)),
        });
    }
    let Some(state_inputs) = &input.states else {
        errors.push(FieldError::new(
            "/robot/states",
            "the robot model needs `states` (or a `grid`)",
        ));
        return None;
    };
    let (states, index) = parse_states(state_inputs, "/robot/states", errors)?;
    let start = match &input.start {
        None => {
            errors.push(FieldError::new(
                "/robot/start",
                "the robot model needs a `start`",
            ));
            None
        }
        Some(id) => lookup(&index, id, "/robot/start", errors),
    };
    let goals = match &input.goals {
        None => {
            errors.push(FieldError::new(
                "/robot/goals",
                "the robot model needs `goals`",
            ));
            None
        }
        Some(goals) => parse_goals(goals, &index, "/robot/goals", errors),
    };
    let transitions = match &input.transitions {
        None => {
            errors.push(FieldError::new(
                "/robot/transitions",
                "the robot model needs `transitions`",
            ));
            None
        }
        Some(t) => Some(t),
    };
    let (start, goals, transitions) = (start?, goals?, transitions?);
    if goals.contains(&start) {
        warnings.push(FieldWarning::new(
            "/robot/start",
            "the start state is a goal",
        ));
    }
    let mdp = parse_transitions(
        transitions,
        &index,
        start,
        &goals,
        "/robot/transitions",
        errors,
        warnings,
    )?;
    Some(RobotModel {
        states,
        index,
        goals,
        mdp,
        grid_size: None,
    })
}
