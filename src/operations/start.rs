//! Starting a session of a scenario: no computation of its own. Once the
//! scenario is computed the session starts where the current version of
//! its prior says, at once; while the scenario computes, it waits for it.

use super::access::another_key;
use super::ids::check_id;
use super::load::body_of;
use super::refusals::{full, key_reused};
use super::scenario_row::load_scenario;
use super::versions::{version_now, version_planner};
use crate::clock::{now_rfc3339, rfc3339_of_millis};
use crate::keys::IssuedKey;
use crate::problem::Problem;
use crate::request::{stored_scenario_settings, SessionOf};
use crate::state::AppState;
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{
    Inserted, Joined, KeyKind, NewKey, NewSession, ScenarioStart, SessionRow, Started, KIND_SESSION,
};
use crate::versions::ScenarioHead;
use crate::views::body::{SessionBody, SessionRecord};
use crate::views::status::Status;
use implicit_goals_core::FieldError;

/// A session as its creation left it.
#[derive(Debug)]
pub struct Created {
    /// Its body, with the key that opens it.
    pub body: SessionBody,
    /// Whether the participant had joined before: the session is theirs
    /// from then.
    pub rejoined: bool,
}

/// Stores a session of `of.scenario` (the request's JSON `text`); the
/// session as created, with a key that opens it alone. With an idempotency
/// key, a repeat of the same bytes gets the same session; a participant
/// who joined before gets their session again.
pub(super) async fn start(
    state: &AppState,
    of: crate::request::SessionOf,
    text: &str,
    key: Option<IdempotencyKey<'_>>,
) -> Result<Created, Problem> {
    let scenario = of.scenario.clone();
    if check_id(&scenario).is_err() {
        return Err(Problem::invalid(vec![FieldError::new(
            "/scenario",
            "a scenario id has 1 to 64 characters from [A-Za-z0-9_-]",
        )]));
    }
    let not_found = |problem: Problem| problem.at("/scenario", "no scenario has this id");
    let head = match state.versions.head(&scenario) {
        Some(head) => head,
        None => {
            let row = load_scenario(state, &scenario).await.map_err(not_found)?;
            match row.status {
                Status::Failed => {
                    return Err(Problem::conflict(format!(
                        "the scenario's computation failed: {}",
                        row.failure.as_deref().unwrap_or("no reason was stored")
                    )))
                }
                Status::Queued | Status::Computing => {
                    let settings = stored_scenario_settings(&row.request);
                    let consented_at = consent(&of, settings.consent.is_some())?;
                    return wait_for(state, &row, &of, consented_at.as_deref(), text, key).await;
                }
                Status::AwaitingAnswer | Status::Finished => {
                    let settings = stored_scenario_settings(&row.request);
                    state.versions.keep_head(
                        &scenario,
                        ScenarioHead {
                            options: row.options.0,
                            warnings: row.warnings.0,
                            learn: settings.learn,
                            asks_consent: settings.consent.is_some(),
                        },
                    )
                }
            }
        }
    };
    let consented_at = consent(&of, head.asks_consent)?;
    let version = version_now(state, &scenario, head.learn).await?;
    let planned = version_planner(state, &scenario, version).await?;
    let id = uuid::Uuid::new_v4().to_string();
    let created_at = now_rfc3339();
    let session_key = IssuedKey::random();
    let attributes = of.attributes.clone().map(serde_json::Value::Object);
    let start = Started {
        status: planned.status,
        prior_version: version,
        step: &planned.step,
        progress: planned.progress,
    };
    let new = NewSession {
        id: &id,
        created_at: &created_at,
        request: text,
        options: &head.options,
        warnings: &head.warnings,
        expires_at: state.settings.expiry_from_now(),
        kind: KIND_SESSION,
        name: of.name.as_deref(),
        of_scenario: Some(ScenarioStart {
            scenario_id: &scenario,
            start: Some(start),
        }),
        joined: Joined {
            participant: of.participant.as_deref(),
            attributes: attributes.as_ref(),
            consented_at: consented_at.as_deref(),
        },
        secret: None,
        key: Some(NewKey {
            digest: &session_key.digest,
            kind: KeyKind::Session,
        }),
    };
    let inserted = state
        .store
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await;
    let (mut body, session_key, rejoined) = match inserted {
        Ok(Inserted::New) => {
            // The session as stored, without reading it back.
            let record = SessionRecord {
                id: id.clone(),
                status: planned.status,
                created_at: created_at.clone(),
                progress: planned.progress,
                options: head.options.clone(),
                answers: Vec::new(),
                failure: None,
                warnings: head.warnings.clone(),
                expires_at: new.expires_at.map(rfc3339_of_millis),
                scenario: Some(scenario.clone()),
                prior_version: Some(version),
            };
            let results = Some(planned.results.clone());
            let body = SessionBody::assemble(record, results, Some(planned.step.clone()));
            (body, session_key, false)
        }
        Ok(Inserted::Repeat(existing)) => {
            let key = another_key(state, &existing).await?;
            let (row, answers) = super::load::load(state, &existing).await?;
            (body_of(state, &row, &answers), key, false)
        }
        Ok(Inserted::Rejoined(existing)) => {
            let key = another_key(state, &existing).await?;
            let (row, answers) = super::load::load(state, &existing).await?;
            (body_of(state, &row, &answers), key, true)
        }
        Ok(Inserted::KeyReused) => return Err(key_reused("session")),
        Ok(Inserted::Full) => return Err(full(state)),
        Err(e) if is_foreign_key_violation(&e) => {
            // Deleted (or expired) since its head was kept.
            state.versions.forget(&scenario);
            return Err(not_found(Problem::not_found(format!(
                "no scenario {scenario:?}"
            ))));
        }
        Err(e) => return Err(e.into()),
    };
    state.live.changed(&scenario);
    if planned.status == Status::Finished && !rejoined {
        super::refit::refit_soon(state, &scenario);
    }
    body.session_key = Some(session_key.key);
    Ok(Created { body, rejoined })
}

/// When the participant consented: now, if they did; a `422` at
/// `/consent` if the scenario asks for consent and they did not.
fn consent(of: &SessionOf, asks: bool) -> Result<Option<String>, Problem> {
    if asks && !of.consent {
        return Err(Problem::invalid(vec![FieldError::new(
            "/consent",
            "this scenario asks for consent: join with \"consent\": true once the participant \
             has agreed to its consent text",
        )]));
    }
    Ok(of.consent.then(now_rfc3339))
}

/// A session of a scenario that is still computing: stored `queued`, it
/// follows the scenario until the scenario's computation ends.
async fn wait_for(
    state: &AppState,
    scenario: &SessionRow,
    of: &SessionOf,
    consented_at: Option<&str>,
    text: &str,
    key: Option<IdempotencyKey<'_>>,
) -> Result<Created, Problem> {
    let mut id = uuid::Uuid::new_v4().to_string();
    let session_key = IssuedKey::random();
    let attributes = of.attributes.clone().map(serde_json::Value::Object);
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: text,
        options: &scenario.options.0,
        warnings: &scenario.warnings.0,
        expires_at: state.settings.expiry_from_now(),
        kind: KIND_SESSION,
        name: of.name.as_deref(),
        of_scenario: Some(ScenarioStart {
            scenario_id: &scenario.id,
            start: None,
        }),
        joined: Joined {
            participant: of.participant.as_deref(),
            attributes: attributes.as_ref(),
            consented_at,
        },
        secret: None,
        key: Some(NewKey {
            digest: &session_key.digest,
            kind: KeyKind::Session,
        }),
    };
    let (session_key, rejoined) = match (state.store)
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?
    {
        Inserted::New => (session_key, false),
        Inserted::Repeat(existing) => {
            id = existing;
            (another_key(state, &id).await?, false)
        }
        Inserted::Rejoined(existing) => {
            id = existing;
            (another_key(state, &id).await?, true)
        }
        Inserted::KeyReused => return Err(key_reused("session")),
        Inserted::Full => return Err(full(state)),
    };
    state.live.changed(&scenario.id);
    let (row, answers) = super::load::load(state, &id).await?;
    let mut body = body_of(state, &row, &answers);
    body.session_key = Some(session_key.key);
    Ok(Created { body, rejoined })
}

/// Whether a write failed on a reference to a row that is gone.
fn is_foreign_key_violation(error: &sqlx::Error) -> bool {
    match error {
        // PostgreSQL's SQLSTATE, SQLite's extended result code.
        sqlx::Error::Database(e) => e
            .code()
            .is_some_and(|code| code == "23503" || code == "787"),
        _ => false,
    }
}
