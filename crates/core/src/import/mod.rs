//! Models in the forms other tools write (docs/api.md, Models): gymnasium's `P`
//! tables, Storm's DRN and PRISM's explicit files. Each is read into the
//! tabular form, and [`origin::Origin`] remembers where each state and transition
//! came from, so that validation's errors point at the field and the line
//! of the text that caused them rather than at fields the client never
//! sent.

mod drn;
mod gymnasium;
pub mod origin;
mod prism;
pub mod tabular;

use crate::fields::{pointer_join, FieldError};
use crate::input::{ModelInput, SessionRequest, StateInput};
use crate::sizes::SizeLimits;
use origin::Origin;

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
