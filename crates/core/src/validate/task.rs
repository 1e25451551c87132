//! Validation: from the wire types of [`crate::input`] to a [`Task`] of
//! dense models over one state space. Every rejection is a [`FieldError`]
//! naming the JSON pointer of the offending field; all errors found are
//! reported at once, nothing panics. Models in other tools' forms are read
//! by [`crate::import`] first, and what validation says about them is moved
//! back to where they came from.

use std::collections::HashMap;

use super::humans::parse_human;
use super::options::{resolve_options, Options};
use super::robot::parse_robot;
use super::states::StateInfo;
use crate::fields::{FieldError, FieldWarning};
use crate::import;
use crate::import::origin::{origin_of, Origin};
use crate::input::{Achievement, SessionRequest};
use crate::mdp::Mdp;
use crate::regions::reaches_goal_almost_surely;
use crate::sizes::SizeLimits;

/// A validated request: the shared state space, the robot model, the human
/// models and the resolved options.
#[derive(Debug, Clone)]
pub struct Task {
    /// States in the robot model's order (row-major for grids): this order
    /// breaks every tie.
    pub states: Vec<StateInfo>,
    /// Id to index.
    pub index: HashMap<String, u32>,
    /// The robot model.
    pub robot: Mdp,
    /// The human models, in request order.
    pub humans: Vec<Mdp>,
    /// Their names (`name`), where given.
    pub human_names: Vec<Option<String>>,
    /// Resolved options.
    pub options: Options,
    /// Things accepted but worth telling the client.
    pub warnings: Vec<FieldWarning>,
}

impl Task {
    /// Validates a session request within `limits`. O(size of the request).
    pub fn from_request(
        request: &SessionRequest,
        limits: &SizeLimits,
    ) -> Result<Task, Vec<FieldError>> {
        if request.humans.len() > limits.humans {
            return Err(limits.check(request));
        }
        // Models in other tools' forms are read into the tabular form
        // first; their errors are moved back to the fields they came from.
        let Some((resolved, origins)) = import::resolve(request, limits)? else {
            return Self::from_tabular(request, limits, &[]);
        };
        let relocate = |errors: Vec<FieldError>| -> Vec<FieldError> {
            errors
                .into_iter()
                .map(|e| match origin_of(&origins, &e.pointer) {
                    Some(origin) => origin.relocate(e),
                    None => e,
                })
                .collect()
        };
        let mut task = Self::from_tabular(&resolved, limits, &origins).map_err(relocate)?;
        for warning in &mut task.warnings {
            if let Some(origin) = origin_of(&origins, &warning.pointer) {
                *warning = origin.relocate_warning(warning);
            }
        }
        Ok(task)
    }

    /// Validates a request whose models are all in our own forms.
    fn from_tabular(
        request: &SessionRequest,
        limits: &SizeLimits,
        origins: &[Option<Origin>],
    ) -> Result<Task, Vec<FieldError>> {
        let mut errors = limits.check(request);
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut warnings = Vec::new();
        let models = request.models();
        for (at, model) in models {
            if let Some(name) = &model.name {
                if !(1..=128).contains(&name.chars().count()) {
                    errors.push(FieldError::new(
                        format!("{at}/name"),
                        "a name has 1 to 128 characters",
                    ));
                }
            }
        }
        let robot = match parse_robot(&request.robot, &mut errors, &mut warnings) {
            Some(robot) => robot,
            None => return Err(errors),
        };
        if request.humans.is_empty() {
            errors.push(FieldError::new(
                "/humans",
                "at least one human model is needed",
            ));
        }
        let mut humans = Vec::with_capacity(request.humans.len());
        for (i, human) in request.humans.iter().enumerate() {
            let at = format!("/humans/{i}");
            // An imported human model lists its own states: all must be
            // the robot's (it may lack some).
            if let Some(origin) = origins.get(i + 1).and_then(Option::as_ref) {
                let foreign = origin.foreign_states(|id| robot.index.contains_key(id));
                if !foreign.is_empty() {
                    errors.extend(foreign);
                    continue;
                }
            }
            if let Some(mdp) = parse_human(human, &robot, &at, &mut errors, &mut warnings) {
                if !mdp.goal_reachable() {
                    errors.push(FieldError::new(
                        at,
                        format!("no goal is reachable from the start in human model {i}"),
                    ));
                }
                humans.push(mdp);
            }
        }
        if !robot.mdp.goal_reachable() {
            errors.push(FieldError::new(
                "/robot",
                "no goal is reachable from the start in the robot model",
            ));
        }
        let options = resolve_options(request.options.as_ref(), &robot.index, &mut errors);
        if !errors.is_empty() {
            return Err(errors);
        }
        let options = options.expect("options resolve when there are no errors");
        if options.achievement == Achievement::AlmostSure && !reaches_goal_almost_surely(&robot.mdp)
        {
            return Err(vec![FieldError::new(
                "/robot",
                "no policy of the robot model reaches a goal with probability 1 \
                 (achievement `almost_sure`)",
            )]);
        }
        Ok(Task {
            states: robot.states,
            index: robot.index,
            robot: robot.mdp,
            humans,
            human_names: request.humans.iter().map(|h| h.name.clone()).collect(),
            options,
            warnings,
        })
    }
}
