//! Creating a session: validate, store, queue (or, for a session of a
//! scenario, start it from the scenario); a repeat with the same
//! idempotency key and body gets the same session.

use super::load::body_of;
use super::refusals::{full, key_reused};
use crate::blocking::run_blocking;
use crate::clock::now_rfc3339;
use crate::entity_tags::entity_tag;
use crate::problem::Problem;
use crate::request::{parse_session_request, session_of_scenario};
use crate::state::AppState;
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{Inserted, NewSession, KIND_SESSION};
use crate::views::body::SessionBody;
use crate::views::options::options_view;
use crate::views::warnings::validation_warnings;

/// Validates a session request (the JSON bytes of `POST /v1/sessions`),
/// stores it and queues its computation; the session as created. With an
/// idempotency key, a repeat of the same bytes gets the same session.
pub async fn create(
    state: &AppState,
    bytes: Vec<u8>,
    idempotency_key: Option<&str>,
) -> Result<SessionBody, Problem> {
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| Problem::bad_request("the body is not UTF-8"))?
        .to_owned();
    let limits = state.settings.limits;
    let body_hash = entity_tag(&bytes);
    let key = idempotency_key.map(|key| IdempotencyKey {
        key,
        body_hash: &body_hash,
    });
    if let Some(of) = session_of_scenario(&bytes) {
        return super::start::start(state, of?, &text, key).await;
    }
    let (request, task) = run_blocking(move || parse_session_request(&bytes, &limits))
        .await
        .map_err(Problem::internal)??;
    let mut id = uuid::Uuid::new_v4().to_string();
    let options = options_view(&task.options, request.options.as_ref());
    let warnings = validation_warnings(&task.warnings);
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: &text,
        options: &options,
        warnings: &warnings,
        expires_at: state.settings.expiry_from_now(),
        kind: KIND_SESSION,
        name: None,
        of_scenario: None,
    };
    let inserted = state
        .store
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?;
    match inserted {
        Inserted::New => state.wake.notify_one(),
        Inserted::Repeat(existing) => id = existing,
        Inserted::KeyReused => return Err(key_reused("session")),
        Inserted::Full => return Err(full(state)),
    }
    let (row, answers) = state
        .store
        .get_just_created(&id)
        .await?
        .ok_or_else(|| Problem::internal(format!("session {id} vanished after its insert")))?;
    Ok(body_of(state, &row, &answers))
}
