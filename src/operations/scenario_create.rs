//! Creating a scenario: validated like a session, stored and queued; the
//! worker computes it once, as it computes a session.

use super::ids::SessionId;
use super::refusals::{full, key_reused};
use super::scenario_read::scenario_snapshot;
use crate::blocking::run_blocking;
use crate::clock::now_rfc3339;
use crate::entity_tags::entity_tag;
use crate::keys;
use crate::problem::Problem;
use crate::request::parse_scenario_request;
use crate::state::AppState;
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{Inserted, Joined, KeyKind, NewKey, NewSession, RowKind};
use crate::views::options::options_view;
use crate::views::scenario::ScenarioBody;
use crate::views::warnings::validation_warnings;

/// Validates a scenario request (the JSON bytes of `POST /v1/scenarios`),
/// stores it and queues its computation; the scenario as created.
pub async fn create_scenario(
    state: &AppState,
    bytes: Vec<u8>,
    idempotency_key: Option<&str>,
) -> Result<ScenarioBody, Problem> {
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| Problem::bad_request("the body is not UTF-8"))?
        .to_owned();
    let limits = state.settings.limits;
    let body_hash = entity_tag(&bytes);
    let (settings, request, task) = run_blocking(move || parse_scenario_request(&bytes, &limits))
        .await
        .map_err(Problem::internal)??;
    let mut id = uuid::Uuid::new_v4().to_string();
    let options = options_view(&task.options, request.options.as_ref());
    let mut validation = task.warnings.clone();
    validation.extend(settings.conditions.alike(settings.learn));
    let warnings = validation_warnings(&validation);
    let secret = keys::new_secret();
    let join_key = keys::join_key(&secret, 0);
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: &text,
        options: &options,
        warnings: &warnings,
        // A scenario is study data: it lives until its own expiry, if any.
        expires_at: settings.participation.expires_at_millis(),
        kind: RowKind::Scenario,
        name: settings.name.as_deref(),
        of_scenario: None,
        joined: Joined::default(),
        secret: Some(&secret),
        key: Some(NewKey {
            digest: &join_key.digest,
            kind: KeyKind::Join,
        }),
    };
    let key = idempotency_key.map(|key| IdempotencyKey {
        key,
        body_hash: &body_hash,
    });
    match (state.store)
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?
    {
        Inserted::New { .. } => state.wake.notify_one(),
        Inserted::Repeat(existing) | Inserted::Rejoined(existing) => id = existing,
        Inserted::KeyReused => return Err(key_reused("scenario")),
        Inserted::Full => return Err(full(state)),
        Inserted::Closed | Inserted::ScenarioFull => {
            return Err(Problem::internal("a scenario was refused as a join"))
        }
    }
    Ok(scenario_snapshot(state, &SessionId::parse(&id)?, true)
        .await?
        .body)
}
