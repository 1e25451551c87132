//! Models in the forms other tools write (docs/api.md, Models): gymnasium's `P`
//! tables, Storm's DRN and PRISM's explicit files. Each is read into the
//! tabular form, and [`Origin`] remembers where each state and transition
//! came from, so that validation's errors point at the field and the line
//! of the text that caused them rather than at fields the client never
//! sent.

mod drn;
mod gymnasium;
mod prism;

use super::fields::{pointer_join, FieldError, FieldWarning};
use super::input::{ModelInput, SessionRequest, StateInput, StateObject, TransitionInput};
use super::model::SizeLimits;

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
    fn at(pointer: &str, line: usize) -> Self {
        Place {
            pointer: pointer.to_owned(),
            line: Some(line),
        }
    }

    /// An error here.
    fn error(&self, message: impl std::fmt::Display) -> FieldError {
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

/// A request with its imported models read, and per model (robot first)
/// where their parts came from.
pub type Resolved = (SessionRequest, Vec<Option<Origin>>);

/// The forms of other tools a model may take, by their field names.
const FORMS: [&str; 3] = ["gymnasium", "drn", "prism"];

fn forms_of(model: &ModelInput) -> Vec<&'static str> {
    let present = [
        model.gymnasium.is_some(),
        model.drn.is_some(),
        model.prism.is_some(),
    ];
    FORMS
        .iter()
        .zip(present)
        .filter_map(|(form, is)| is.then_some(*form))
        .collect()
}

/// Reads every imported model of `request` into the tabular form: the
/// request as validation sees it, and per model (robot first) where its
/// parts came from (`None` for models sent in our own forms). `None` when
/// no model is imported: the request is validated as it is, uncopied.
pub fn resolve(
    request: &SessionRequest,
    limits: &SizeLimits,
) -> Result<Option<Resolved>, Vec<FieldError>> {
    let imported = |m: &ModelInput| !forms_of(m).is_empty() || m.goal_label.is_some();
    if !request.models().any(|(_, m)| imported(m)) {
        return Ok(None);
    }
    let mut errors = Vec::new();
    let mut origins = Vec::with_capacity(request.humans.len() + 1);
    let mut resolved = SessionRequest {
        robot: ModelInput::default(),
        humans: Vec::with_capacity(request.humans.len()),
        options: request.options.clone(),
    };
    let models = request.models();
    for (at, model) in models {
        let (model, origin) = match resolve_model(model, &at, limits, &mut errors) {
            Some((tabular, origin)) => (tabular, Some(origin)),
            None => (model.clone(), None),
        };
        if at == "/robot" {
            resolved.robot = model;
        } else {
            resolved.humans.push(model);
        }
        origins.push(origin);
    }
    if errors.is_empty() {
        Ok(Some((resolved, origins)))
    } else {
        Err(errors)
    }
}

/// One model: `None` when it is in one of our own forms (or wrong, with
/// the errors pushed).
fn resolve_model(
    model: &ModelInput,
    at: &str,
    limits: &SizeLimits,
    errors: &mut Vec<FieldError>,
) -> Option<(ModelInput, Origin)> {
    let forms = forms_of(model);
    if forms.is_empty() {
        if model.goal_label.is_some() {
            errors.push(FieldError::new(
                pointer_join(at, "goal_label"),
                "`goal_label` goes with a `drn` or `prism` model",
            ));
        }
        return None;
    }
    if forms.len() > 1 {
        errors.push(FieldError::new(
            pointer_join(at, forms[1]),
            format!(
                "a model has one form; this one has both `{}` and `{}`",
                forms[0], forms[1]
            ),
        ));
        return None;
    }
    let form = forms[0];
    let own = [
        ("states", model.states.is_some()),
        ("start", model.start.is_some()),
        ("goals", model.goals.is_some()),
        ("transitions", model.transitions.is_some()),
        ("grid", model.grid.is_some()),
    ];
    let before = errors.len();
    for (field, present) in own {
        if present {
            errors.push(FieldError::new(
                pointer_join(at, field),
                format!("a `{form}` model takes no `{field}`: the tool's form defines it"),
            ));
        }
    }
    if form == "gymnasium" && model.goal_label.is_some() {
        errors.push(FieldError::new(
            pointer_join(at, "goal_label"),
            "a `gymnasium` model takes no `goal_label`: its goals are `goals` or the rewarded terminal states",
        ));
    }
    if errors.len() != before {
        return None;
    }
    let goal_label = model.goal_label.as_deref().unwrap_or("goal");
    let field = pointer_join(at, form);
    let tabular = match (form, &model.gymnasium, &model.drn, &model.prism) {
        ("gymnasium", Some(g), _, _) => gymnasium::read(g, &field, limits, errors),
        ("drn", _, Some(text), _) => drn::read(text, goal_label, &field, limits, errors),
        ("prism", _, _, Some(files)) => prism::read(files, goal_label, &field, limits, errors),
        _ => unreachable!("forms_of found the form"),
    }?;
    let origin = Origin {
        model: at.to_owned(),
        field,
        states: tabular
            .states
            .iter()
            .map(|(s, place)| (s.id.clone(), place.clone()))
            .collect(),
        transitions: tabular.transitions.iter().map(|(_, p)| p.clone()).collect(),
    };
    let is_robot = at == "/robot";
    let converted = ModelInput {
        // A human model inherits the robot's states; `Origin` keeps its
        // own, which must all be the robot's.
        states: is_robot.then(|| {
            tabular
                .states
                .into_iter()
                .map(|(s, _)| StateInput::Object(s))
                .collect()
        }),
        start: Some(tabular.start),
        goals: Some(tabular.goals),
        transitions: Some(tabular.transitions.into_iter().map(|(t, _)| t).collect()),
        name: model.name.clone(),
        ..ModelInput::default()
    };
    Some((converted, origin))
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

/// Parses a probability as a tool writes it: a decimal (`0.5`, `1e-3`) or
/// an exact rational (`1/3`).
fn probability(text: &str) -> Option<f64> {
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
fn add_outcome(outcomes: &mut Vec<(String, f64)>, target: &str, p: f64) {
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
