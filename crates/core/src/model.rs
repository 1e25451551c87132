//! Validation: from the wire types of [`super::input`] to a [`Task`] of
//! dense models over one state space. Every rejection is a [`FieldError`]
//! naming the JSON pointer of the offending field; all errors found are
//! reported at once, nothing panics.

use std::collections::HashMap;

use super::fields::{pointer_join, FieldError, FieldWarning};
use super::grid::Grid;
use super::import;
use super::input::Achievement;
use super::input::{ModelInput, Outcomes, SessionRequest, StateInput, TransitionInput};
use super::mdp::{Mdp, MdpBuilder};
use super::options::{resolve_options, Options};
use super::regions::reaches_goal_almost_surely;

/// Tolerance on the sum of an outcome distribution.
pub const PROBABILITY_SUM_TOLERANCE: f64 = 1e-6;
/// Longest state id, in characters.
pub const MAX_ID_CHARS: usize = 128;

/// Size limits of one request, checked before anything else is validated,
/// so an oversized model is rejected in one pass over its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SizeLimits {
    /// States per model, grid cells included: past the default, one
    /// dominator pass or product model no longer fits a request's budget.
    pub states: usize,
    /// Transitions per tabular model.
    pub transitions: usize,
    /// Outcomes per transition.
    pub outcomes: usize,
    /// Human models per request.
    pub humans: usize,
    /// Bytes of one text of another tool's form (a DRN file, a `.tra`).
    pub import_bytes: usize,
}

impl Default for SizeLimits {
    fn default() -> Self {
        SizeLimits {
            states: 1_000_000,
            transitions: 4_000_000,
            outcomes: 10_000,
            humans: 10_000,
            import_bytes: 64 * 1024 * 1024,
        }
    }
}

impl SizeLimits {
    /// No limits: for requests accepted before (limits may have changed since).
    pub const NONE: SizeLimits = SizeLimits {
        states: usize::MAX,
        transitions: usize::MAX,
        outcomes: usize::MAX,
        humans: usize::MAX,
        import_bytes: usize::MAX,
    };

    /// Every limit `request` exceeds, pointing at the field.
    pub fn check(&self, request: &SessionRequest) -> Vec<FieldError> {
        let mut errors = Vec::new();
        self.check_model(&request.robot, "/robot", &mut errors);
        if request.humans.len() > self.humans {
            errors.push(FieldError::new(
                "/humans",
                format!(
                    "at most {} human models, got {}",
                    self.humans,
                    request.humans.len()
                ),
            ));
        } else {
            for (i, human) in request.humans.iter().enumerate() {
                self.check_model(human, &pointer_join("/humans", i), &mut errors);
            }
        }
        errors
    }

    fn check_model(&self, model: &ModelInput, at: &str, errors: &mut Vec<FieldError>) {
        if let Some(grid) = &model.grid {
            let cells = grid.rows.len() * grid.rows.first().map_or(0, |r| r.chars().count());
            if cells > self.states {
                errors.push(FieldError::new(
                    pointer_join(&pointer_join(at, "grid"), "rows"),
                    format!("at most {} cells, this grid has {cells}", self.states),
                ));
            }
        }
        if let Some(states) = model.states.as_ref().filter(|s| s.len() > self.states) {
            errors.push(FieldError::new(
                pointer_join(at, "states"),
                format!("at most {} states, got {}", self.states, states.len()),
            ));
        }
        let Some(transitions) = &model.transitions else {
            return;
        };
        let transitions_at = pointer_join(at, "transitions");
        if transitions.len() > self.transitions {
            errors.push(FieldError::new(
                transitions_at,
                format!(
                    "at most {} transitions, got {}",
                    self.transitions,
                    transitions.len()
                ),
            ));
            return;
        }
        for (j, t) in transitions.iter().enumerate() {
            if t.outcomes.0.len() > self.outcomes {
                errors.push(FieldError::new(
                    pointer_join(&pointer_join(&transitions_at, j), "outcomes"),
                    format!(
                        "at most {} outcomes, got {}",
                        self.outcomes,
                        t.outcomes.0.len()
                    ),
                ));
            }
        }
    }
}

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

/// A validated problem: the shared state space, the robot model, the human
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
        let mut problem = Self::from_tabular(&resolved, limits, &origins).map_err(relocate)?;
        for warning in &mut problem.warnings {
            if let Some(origin) = origin_of(&origins, &warning.pointer) {
                *warning = origin.relocate_warning(warning);
            }
        }
        Ok(problem)
    }

    /// Validates a request whose models are all in our own forms.
    fn from_tabular(
        request: &SessionRequest,
        limits: &SizeLimits,
        origins: &[Option<import::Origin>],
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

/// The origin of the model a pointer points into, if that model was
/// imported.
fn origin_of<'a>(
    origins: &'a [Option<import::Origin>],
    pointer: &str,
) -> Option<&'a import::Origin> {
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

/// The robot model with the state space it defines.
struct RobotModel {
    states: Vec<StateInfo>,
    index: HashMap<String, u32>,
    goals: Vec<u32>,
    mdp: Mdp,
    grid_size: Option<(usize, usize)>,
}

fn parse_robot(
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

fn parse_human(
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

fn reject_tabular_fields(input: &ModelInput, at: &str, errors: &mut Vec<FieldError>) {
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

fn parse_grid(
    input: &super::input::GridInput,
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

type StateSpace = (Vec<StateInfo>, HashMap<String, u32>);

fn parse_states(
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

fn lookup(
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

fn parse_goals(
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

/// Builds the dense model of a transition list. O(transitions + outcomes).
fn parse_transitions(
    transitions: &[TransitionInput],
    index: &HashMap<String, u32>,
    start: u32,
    goals: &[u32],
    at: &str,
    errors: &mut Vec<FieldError>,
    warnings: &mut Vec<FieldWarning>,
) -> Option<Mdp> {
    let before = errors.len();
    let n = index.len();
    let mut is_goal = vec![false; n];
    for &g in goals {
        is_goal[g as usize] = true;
    }
    // Per state, the accepted transitions (input index, outcomes) in input order.
    type Accepted = (usize, Vec<(u32, f64)>);
    let mut by_state: Vec<Vec<Accepted>> = vec![Vec::new(); n];
    let mut seen: rustc_hash::FxHashMap<(u32, &str), usize> = Default::default();
    for (j, t) in transitions.iter().enumerate() {
        // Pointers are made only for errors: a valid model of millions of
        // transitions makes none.
        let t_at = || pointer_join(at, j);
        let from = match index.get(&t.from) {
            Some(&s) => Some(s),
            None => {
                errors.push(FieldError::new(
                    pointer_join(&t_at(), "from"),
                    format!("unknown state {:?}", t.from),
                ));
                None
            }
        };
        if t.action.is_empty() {
            errors.push(FieldError::new(
                pointer_join(&t_at(), "action"),
                "an action name must not be empty",
            ));
        }
        let outcomes = parse_outcomes(
            &t.outcomes,
            index,
            || pointer_join(&t_at(), "outcomes"),
            errors,
        );
        let Some(from) = from else { continue };
        if let Some(first) = seen.insert((from, t.action.as_str()), j) {
            errors.push(FieldError::new(
                t_at(),
                format!(
                    "duplicate transition for ({:?}, {:?}), first at {at}/{first}",
                    t.from, t.action
                ),
            ));
            continue;
        }
        let Some(outcomes) = outcomes else { continue };
        if is_goal[from as usize] {
            warnings.push(FieldWarning::new(
                t_at(),
                format!(
                    "transitions out of goal state {:?} are ignored (goals are absorbing)",
                    t.from
                ),
            ));
            continue;
        }
        by_state[from as usize].push((j, outcomes));
    }
    if errors.len() != before {
        return None;
    }
    let mut builder = MdpBuilder::new(n, start, is_goal);
    for actions in &by_state {
        for (j, outcomes) in actions {
            builder.action(&transitions[*j].action, outcomes.iter().copied());
        }
        builder.end_state();
    }
    Some(builder.finish())
}

fn parse_outcomes(
    outcomes: &Outcomes,
    index: &HashMap<String, u32>,
    at: impl Fn() -> String,
    errors: &mut Vec<FieldError>,
) -> Option<Vec<(u32, f64)>> {
    let before = errors.len();
    if outcomes.0.is_empty() {
        errors.push(FieldError::new(at(), "at least one outcome is needed"));
        return None;
    }
    let mut result = Vec::with_capacity(outcomes.0.len());
    let mut sum = 0.0;
    for (id, p) in &outcomes.0 {
        let target = index.get(id).copied();
        if target.is_none() {
            errors.push(FieldError::new(
                pointer_join(&at(), id),
                format!("unknown state {id:?}"),
            ));
        }
        if !(*p > 0.0 && *p <= 1.0) {
            errors.push(FieldError::new(
                pointer_join(&at(), id),
                format!("a probability must be in (0, 1], got {p}"),
            ));
            continue;
        }
        sum += p;
        if let Some(t) = target {
            result.push((t, *p));
        }
    }
    if errors.len() == before && (sum - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        errors.push(FieldError::new(
            at(),
            format!("probabilities must sum to 1 (within {PROBABILITY_SUM_TOLERANCE}), they sum to {sum}"),
        ));
    }
    (errors.len() == before).then_some(result)
}
