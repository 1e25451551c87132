//! Starting a session of a scenario: no computation of its own. Once the
//! scenario is computed the session starts where the current version of
//! its prior says, at once; while the scenario computes, it waits for it.

use super::load::{body_of, load_scenario};
use super::refusals::{full, key_reused};
use super::versions::{current_version, version_planner};
use crate::clock::now_rfc3339;
use crate::problem::Problem;
use crate::request::SessionOf;
use crate::state::AppState;
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{Inserted, NewSession, ScenarioStart, Started, KIND_SESSION};
use crate::views::body::SessionBody;
use crate::views::status::Status;

/// Stores a session of `of.scenario` (the request's JSON `text`); the
/// session as created. With an idempotency key, a repeat of the same bytes
/// gets the same session.
pub(super) async fn start(
    state: &AppState,
    of: crate::request::SessionOf,
    text: &str,
    key: Option<IdempotencyKey<'_>>,
) -> Result<SessionBody, Problem> {
    let SessionOf { scenario, name } = of;
    let row = load_scenario(state, &scenario)
        .await
        .map_err(|problem| problem.at("/scenario", "no scenario has this id"))?;
    let planned = match row.status {
        Status::Failed => {
            return Err(Problem::conflict(format!(
                "the scenario's computation failed: {}",
                row.failure.as_deref().unwrap_or("no reason was stored")
            )))
        }
        Status::Queued | Status::Computing => None,
        Status::AwaitingAnswer | Status::Finished => {
            let version = current_version(state, &row).await?;
            Some((version, version_planner(state, &scenario, version).await?))
        }
    };
    let mut id = uuid::Uuid::new_v4().to_string();
    let start = planned.as_ref().map(|(version, planned)| Started {
        status: planned.status,
        prior_version: *version,
        results: &planned.results,
        step: &planned.step,
        progress: planned.progress,
    });
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: text,
        options: &row.options.0,
        warnings: &row.warnings.0,
        expires_at: state.settings.expiry_from_now(),
        kind: KIND_SESSION,
        name: name.as_deref(),
        of_scenario: Some(ScenarioStart {
            scenario_id: &scenario,
            start,
        }),
    };
    match (state.store)
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?
    {
        Inserted::New => {}
        Inserted::Repeat(existing) => id = existing,
        Inserted::KeyReused => return Err(key_reused("session")),
        Inserted::Full => return Err(full(state)),
    }
    state.live.changed(&scenario);
    if planned.is_some_and(|(_, p)| p.status == Status::Finished) {
        super::refit::refit_soon(state, &scenario);
    }
    let (row, answers) = super::load::load(state, &id).await?;
    Ok(body_of(state, &row, &answers))
}
