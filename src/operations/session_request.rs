//! The request of a session or a scenario, as posted or with imported
//! models in the tabular form they were read into.

use super::ids::SessionId;
use serde::Deserialize;

use super::access::{may_draw, Access};
use super::load::load;
use super::scenario_row::load_scenario;
use crate::blocking::run_blocking;
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;

/// The request as it was posted (its JSON text). A participant (the
/// session's key) may read it only when the scenario shows the drawing,
/// and then gets the robot's model alone: what the page draws, and
/// nothing of the study's design.
pub async fn session_request(
    state: &AppState,
    access: &Access,
    id: &SessionId,
    forms: ModelForms,
) -> Result<String, Problem> {
    let (row, _) = load(state, id).await?;
    let Some(scenario) = &row.scenario_id else {
        may_draw(access, false)?;
        return models_request(row.request, forms).await;
    };
    // A session of a scenario draws the scenario's models.
    let scenario = load_scenario(state, scenario).await?;
    let rules = stored_scenario_settings(&scenario.request).participation;
    may_draw(access, rules.shows_drawing())?;
    let text = models_request(scenario.request, forms).await?;
    match access {
        Access::Session(_) => Ok(robot_only(&text)),
        _ => Ok(text),
    }
}

/// `{"robot": …}` of a request's text.
fn robot_only(text: &str) -> String {
    let request: serde_json::Value = serde_json::from_str(text).unwrap_or_default();
    serde_json::json!({ "robot": request["robot"] }).to_string()
}

/// The scenario's request: its models and options as posted (or with
/// imported models in tabular form), without the scenario's own fields.
pub async fn scenario_request(
    state: &AppState,
    id: &SessionId,
    forms: ModelForms,
) -> Result<String, Problem> {
    let row = load_scenario(state, id.as_str()).await?;
    models_request(row.request, forms).await
}

/// A stored request (a session's or a scenario's) as a session request, in
/// `forms`.
async fn models_request(text: String, forms: ModelForms) -> Result<String, Problem> {
    let text = crate::request::models_of_request(&text);
    match forms {
        ModelForms::AsPosted => Ok(text),
        ModelForms::Tabular => run_blocking(move || tabular_request(&text))
            .await
            .map_err(Problem::internal)?,
    }
}

/// How [`request`] shows the models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelForms {
    /// As they were posted.
    AsPosted,
    /// Those posted in another tool's form (docs/api.md, Models) in the tabular form
    /// they were read into, so that a client can draw them.
    Tabular,
}

/// A stored request with every imported model in its tabular form.
fn tabular_request(text: &str) -> Result<String, Problem> {
    use implicit_goals_core::input::SessionRequest;
    use serde_json::Value;
    let parsed: SessionRequest = crate::request::from_json(text.as_bytes())?;
    let resolved =
        implicit_goals_core::import::resolve(&parsed, &implicit_goals_core::SizeLimits::NONE)
            .map_err(Problem::invalid)?;
    let Some((resolved, origins)) = resolved else {
        return Ok(text.to_owned());
    };
    let mut request: Value = serde_json::from_str(text).map_err(Problem::internal)?;
    for (i, (origin, model)) in origins
        .iter()
        .zip(std::iter::once(&resolved.robot).chain(&resolved.humans))
        .enumerate()
    {
        if origin.is_some() {
            let slot = if i == 0 {
                &mut request["robot"]
            } else {
                &mut request["humans"][i - 1]
            };
            *slot = serde_json::to_value(model).map_err(Problem::internal)?;
        }
    }
    Ok(serde_json::to_string(&request).expect("a JSON value serializes"))
}
