//! Creating a session: validate, store, queue (or, for a session of a
//! scenario, start it from the scenario); a repeat with the same
//! idempotency key and body gets the same session.

use super::access::{another_key, may_start, Access};
use super::body::body_of;
use super::refusals::{full, key_reused};
use super::start::Created;
use crate::blocking::run_blocking;
use crate::clock::now_rfc3339;
use crate::entity_tags::entity_tag;
use crate::keys::IssuedKey;
use crate::problem::Problem;
use crate::request::{parse_session_request, session_of_scenario};
use crate::state::AppState;
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{Inserted, Joined, KeyKind, NewKey, NewSession, RowKind};
use crate::views::options::options_view;
use crate::views::warnings::validation_warnings;

/// Validates a session request (the JSON bytes of `POST /v1/sessions`),
/// stores it and queues its computation; the session as created, with a
/// key that opens it alone. With an idempotency key, a repeat of the same
/// bytes gets the same session (with a new key; the earlier ones stay
/// valid). A session of its own models is the operator's to start; one of a
/// scenario, also its join key holder's.
pub async fn create(
    state: &AppState,
    bytes: Vec<u8>,
    idempotency_key: Option<&str>,
    access: &Access,
) -> Result<Created, Problem> {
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
        let of = of?;
        may_start(access, Some(&of.scenario))?;
        return super::start::start(state, of, &text, key, access).await;
    }
    may_start(access, None)?;
    let (request, task) = run_blocking(move || parse_session_request(&bytes, &limits))
        .await
        .map_err(Problem::internal)??;
    let mut id = uuid::Uuid::new_v4().to_string();
    let options = options_view(&task.options, request.options.as_ref());
    let warnings = validation_warnings(&task.warnings);
    let session_key = IssuedKey::random();
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: &text,
        options: &options,
        warnings: &warnings,
        expires_at: state.settings.expiry_from_now(),
        kind: RowKind::Session,
        name: None,
        of_scenario: None,
        joined: Joined::default(),
        secret: None,
        key: Some(NewKey {
            digest: &session_key.digest,
            kind: KeyKind::Session,
        }),
    };
    let inserted = state
        .store
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?;
    let session_key = match inserted {
        Inserted::New { .. } => {
            state.wake.notify_one();
            session_key
        }
        Inserted::Repeat(existing) | Inserted::Rejoined(existing) => {
            id = existing;
            another_key(state, &id).await?
        }
        Inserted::KeyReused => return Err(key_reused("session")),
        Inserted::Full => return Err(full(state)),
        Inserted::Closed | Inserted::ScenarioFull => {
            return Err(Problem::internal(
                "a session of its own models was refused as a join",
            ))
        }
    };
    let (row, answers) = state
        .store
        .get_just_created(&id)
        .await?
        .ok_or_else(|| Problem::internal(format!("session {id} vanished after its insert")))?;
    let mut body = body_of(state, &row, &answers, None).await?;
    body.session_key = Some(session_key.key);
    Ok(Created {
        body,
        rejoined: false,
    })
}
