//! Reading a scenario: its body (with the current prior and the stats of
//! its sessions) now or once it settles, and a version of its prior.

use super::ids::SessionId;
use std::time::Duration;

use super::read::hold_for;
use super::scenario_row::load_scenario;
use super::versions::{prior_view, version_now, version_planner};
use crate::clock::{now_millis, rfc3339_of_millis};
use crate::entity_tags::entity_tag;
use crate::keys;
use crate::participation::Participation;
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::records::SessionRow;
use crate::views::scenario::{join_path, stats_of, ConditionView, PriorView, ScenarioBody};
use crate::views::status::Status;

/// A scenario body as sent, with its entity tag.
pub struct ScenarioSnapshot {
    /// The body.
    pub body: ScenarioBody,
    /// Its JSON.
    pub bytes: Vec<u8>,
    /// Its entity tag.
    pub tag: String,
}

/// The scenario now; `just_created`: even if it has just expired (the
/// `202` of its creation carries its body whatever its lifetime).
pub async fn scenario_snapshot(
    state: &AppState,
    id: &SessionId,
    just_created: bool,
) -> Result<ScenarioSnapshot, Problem> {
    let id = id.as_str();
    let row = if just_created {
        (state.store.get_just_created(id).await?)
            .map(|(row, _)| row)
            .filter(SessionRow::is_scenario)
            .ok_or_else(|| Problem::internal(format!("scenario {id} vanished after its insert")))?
    } else {
        load_scenario(state, id).await?
    };
    let body = scenario_body(state, row).await?;
    let bytes = serde_json::to_vec(&body).expect("the body serializes");
    let tag = entity_tag(&bytes);
    Ok(ScenarioSnapshot { body, bytes, tag })
}

async fn scenario_body(state: &AppState, row: SessionRow) -> Result<ScenarioBody, Problem> {
    let settings = stored_scenario_settings(&row.request);
    let computed = matches!(row.status, Status::AwaitingAnswer | Status::Finished);
    let names = settings.conditions.names();
    let mut conditions = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let learn = settings.conditions.learns(i, settings.learn);
        let mut view = ConditionView {
            name: name.clone(),
            learn,
            options: None,
            prior_version: None,
            expected_cost: None,
        };
        if computed {
            let version = version_now(state, &row.id, name, learn).await?;
            let planned = version_planner(state, &row.id, name, version).await?;
            view.options = Some(planned.options.clone());
            view.prior_version = Some(version);
            view.expected_cost = Some(planned.planner.words.results().expected_cost);
        }
        conditions.push(view);
    }
    // The scenario's prior and costs are its first condition's.
    let first = &conditions[0];
    let prior = match first.prior_version {
        Some(version) => Some(prior_view(state, &row, &first.name, Some(version)).await?),
        None => None,
    };
    let expected_cost = first.expected_cost;
    // The candidates and sets of every condition and version are the
    // scenario's.
    let results = match computed {
        true => Some(
            version_planner(state, &row.id, &first.name, 0)
                .await?
                .planner
                .words
                .results()
                .clone(),
        ),
        false => None,
    };
    let ids: Vec<String> = (results.iter())
        .flat_map(|r| r.candidates.iter().map(|c| c.state.clone()))
        .collect();
    let tallies = state.store.tallies(&row.id).await?;
    let progress = (state.live.computations.progress(&row.id)).or_else(|| row.stored_progress());
    let join_key = (state.store.scenario_keys(&row.id).await?)
        .and_then(|k| Some(keys::join_key(k.secret.as_deref()?, k.join_generation).key));
    Ok(ScenarioBody {
        id: row.id.clone(),
        name: row.name,
        status: row.status,
        progress,
        options: row.options.0,
        candidates: results.as_ref().map(|r| r.candidates.clone()),
        unachievable: results.as_ref().map(|r| r.unachievable.clone()),
        maximal_sets: results.as_ref().map(|r| r.maximal_sets.clone()),
        expected_cost,
        learn: settings.learn,
        prior,
        stats: stats_of(&names, &tallies, &ids),
        conditions,
        replace_abandoned: settings.conditions.replace_abandoned,
        created_at: row.created_at,
        expires_at: row.expires_at.map(rfc3339_of_millis),
        failure: row.failure,
        warnings: row.warnings.0,
        join_path: join_key.as_deref().map(|key| join_path(&row.id, key)),
        join_key,
        closed_at: row
            .closed_at
            .or_else(|| passed_closing(&settings.participation)),
    })
}

/// A scenario's `closes_at`, once it has passed: it closed then.
fn passed_closing(rules: &Participation) -> Option<String> {
    let at = rules.closes_at_millis()?;
    (at <= now_millis()).then(|| rfc3339_of_millis(at))
}

/// The scenario, held up to `wait` while it computes, or while
/// `unchanged` holds of it.
pub async fn scenario(
    state: &AppState,
    id: &SessionId,
    wait: Duration,
    settled: impl Fn(&ScenarioSnapshot) -> bool,
) -> Result<ScenarioSnapshot, Problem> {
    hold_for(
        state,
        id.as_str(),
        wait,
        || scenario_snapshot(state, id, false),
        settled,
    )
    .await
}

/// A version of the prior of the scenario's condition (none: the current
/// version; no condition: the first); `404` for a condition it lacks,
/// `409` until the scenario is computed.
pub async fn prior(
    state: &AppState,
    id: &SessionId,
    condition: Option<&str>,
    version: Option<i64>,
) -> Result<PriorView, Problem> {
    let id = id.as_str();
    let row = load_scenario(state, id).await?;
    let names = stored_scenario_settings(&row.request).conditions.names();
    let condition = match condition {
        None => names[0].as_str(),
        Some(name) if names.iter().any(|n| n == name) => name,
        Some(name) => {
            return Err(Problem::not_found(format!(
                "scenario {id:?} has no condition {name:?}; it has {}",
                names.join(", ")
            ))
            .at("/condition", "no such condition"))
        }
    };
    match row.status {
        Status::AwaitingAnswer | Status::Finished => {
            prior_view(state, &row, condition, version).await
        }
        Status::Failed | Status::Abandoned => Err(Problem::conflict(format!(
            "the scenario's computation failed: {}",
            row.failure.as_deref().unwrap_or("no reason was stored")
        ))),
        Status::Queued | Status::Computing => Err(Problem::conflict(
            "the scenario is still being computed; its prior exists once it is",
        )),
    }
}
