//! Starting a session of a scenario: no computation of its own. Once the
//! scenario is computed the session starts where the current version of
//! its prior says, at once; while the scenario computes, it waits for it.
//! A join is taken only as the scenario's rules of taking part allow
//! (consent, closing, its number of sessions, its rate).

use std::sync::Arc;

use super::access::{another_key, Access};
use super::body::{body_of, completion};
use super::ids::{check_id, SessionId};
use super::refusals::{full, key_reused};
use super::scenario_row::load_scenario;
use super::versions::{version_now, version_planner};
use crate::clock::{now_millis, now_rfc3339, rfc3339_of_millis};
use crate::conditions::BlockOrder;
use crate::keys::IssuedKey;
use crate::live::versions::{ScenarioHead, VersionPlanner};
use crate::participation::Participation;
use crate::problem::Problem;
use crate::request::{stored_scenario_settings, SessionOf};
use crate::state::AppState;
use crate::store::idempotency::IdempotencyKey;
use crate::store::records::{
    Assignment, Inserted, Joined, KeyKind, NewKey, NewSession, RowKind, ScenarioStart, SessionRow,
    Started,
};
use crate::views::body::{SessionBody, SessionRecord};
use crate::views::status::Status;
use axum::http::StatusCode;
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

/// Where the scenario of a join is.
enum Scenario {
    /// Computed: sessions start at once.
    Computed(Arc<ScenarioHead>),
    /// Still computing: sessions wait for it, each in its condition.
    Computing(Box<(SessionRow, ScenarioHead)>),
}

/// Stores a session of `of.scenario` (the request's JSON `text`); the
/// session as created, with a key that opens it alone. With an idempotency
/// key, a repeat of the same bytes gets the same session; a participant
/// who joined before gets their session again.
pub(super) async fn start(
    state: &AppState,
    of: SessionOf,
    text: &str,
    key: Option<IdempotencyKey<'_>>,
    access: &Access,
) -> Result<Created, Problem> {
    if check_id(&of.scenario).is_err() {
        return Err(Problem::invalid(vec![FieldError::new(
            "/scenario",
            "a scenario id has 1 to 64 characters from [A-Za-z0-9_-]",
        )]));
    }
    if let Some(participant) = &of.participant {
        // A participant who joined before comes back, whatever the rules
        // say of new joins now.
        if let Some(id) = state.store.joined(&of.scenario, participant).await? {
            return existing(state, Inserted::Rejoined(id)).await;
        }
    }
    let scenario = find(state, &of.scenario).await?;
    let rules = match &scenario {
        Scenario::Computed(head) => &head.participation,
        Scenario::Computing(waiting) => &waiting.1.participation,
    };
    let consented_at = admit(state, access, &of, rules).await?;
    let session_key = IssuedKey::random();
    let attributes = (rules.attributes_of(of.parameters.as_ref(), of.attributes.as_ref()))
        .map(serde_json::Value::Object);
    let abandon_after = i64::try_from(rules.abandon_after_secs())
        .unwrap_or(i64::MAX / 1000)
        .saturating_mul(1000);
    let joined = Joined {
        abandon_after: Some(abandon_after),
        max_sessions: rules.max_sessions.map(|n| n as i64),
        participant: of.participant.as_deref(),
        attributes: attributes.as_ref(),
        consented_at: consented_at.as_deref(),
    };
    let created = match &scenario {
        Scenario::Computed(head) => {
            start_computed(state, head, &of, joined, &session_key, text, key).await?
        }
        Scenario::Computing(waiting) => {
            let (row, head) = &**waiting;
            wait_for(state, row, head, &of, joined, &session_key, text, key).await?
        }
    };
    state.live.changes.changed(&of.scenario);
    Ok(created)
}

/// The scenario `id` as a join needs it: a `404` at `/scenario` when it
/// is not there, a `409` when its computation failed.
async fn find(state: &AppState, id: &str) -> Result<Scenario, Problem> {
    if let Some(head) = state.versions.head(id) {
        if (head.participation.expires_at_millis()).is_none_or(|at| at > now_millis()) {
            return Ok(Scenario::Computed(head));
        }
        // Expired: the store no longer shows it.
        state.versions.forget(id);
    }
    let row = load_scenario(state, id)
        .await
        .map_err(not_found_at_scenario)?;
    if let Status::Failed | Status::Abandoned = row.status {
        return Err(Problem::conflict(format!(
            "the scenario's computation failed: {}",
            row.failure.as_deref().unwrap_or("no reason was stored")
        )));
    }
    let settings = stored_scenario_settings(&row.request);
    let assignment = match settings.conditions.count() {
        1 => None,
        k => {
            let keys = state.store.scenario_keys(id).await?;
            // Scenarios stored before they had a secret had no conditions.
            let secret = keys.and_then(|k| k.secret).unwrap_or_else(|| id.to_owned());
            Some(Assignment {
                order: BlockOrder::new(&secret, k),
                replace_abandoned: settings.conditions.replace_abandoned,
            })
        }
    };
    let head = ScenarioHead {
        options: row.options.0.clone(),
        warnings: row.warnings.0.clone(),
        learn: settings.learn,
        participation: settings.participation,
        names: settings.conditions.names(),
        conditions: settings.conditions,
        assignment,
    };
    match row.status {
        Status::AwaitingAnswer | Status::Finished => {
            Ok(Scenario::Computed(state.versions.keep_head(id, head)))
        }
        _ => Ok(Scenario::Computing(Box::new((row, head)))),
    }
}

fn not_found_at_scenario(problem: Problem) -> Problem {
    problem.at("/scenario", "no scenario has this id")
}

/// Whether the scenario's rules take this join now (its join key's rate,
/// its closing time, its consent); when the participant consented.
/// Closing by the operator and the number of sessions are checked where
/// the session is stored, so that they hold across processes.
async fn admit(
    state: &AppState,
    access: &Access,
    of: &SessionOf,
    rules: &Participation,
) -> Result<Option<String>, Problem> {
    if matches!(access, Access::Join(_)) {
        if let Err(wait) = state.joins.take(&of.scenario, rules.joins_per_minute()) {
            return Err(Problem::too_many_requests(
                format!(
                    "this scenario takes at most {} joins a minute with its join key; try \
                     again in a moment",
                    rules.joins_per_minute()
                ),
                wait,
            ));
        }
    }
    if rules
        .closes_at_millis()
        .is_some_and(|at| now_millis() >= at)
    {
        return Err(closed());
    }
    if rules.consent.is_some() && !of.consent {
        // A join refused anyway is told why: a page that cannot know
        // whether its participant joined before tries without consent.
        let row = load_scenario(state, &of.scenario).await?;
        if row.closed_at.is_some() {
            return Err(closed());
        }
        if let Some(max) = rules.max_sessions {
            if state.store.session_counts(&of.scenario).await?.sessions >= max as i64 {
                return Err(scenario_full());
            }
        }
        return Err(Problem::invalid(vec![FieldError::new(
            "/consent",
            "this scenario asks for consent: join with \"consent\": true once the participant \
             has agreed to its consent text",
        )]));
    }
    Ok(of.consent.then(now_rfc3339))
}

/// The `409` of a join to a full scenario.
fn scenario_full() -> Problem {
    Problem::of_kind(
        StatusCode::CONFLICT,
        "scenario-full",
        "this scenario has as many participants as it takes",
    )
}

/// The `409` of a join to a closed scenario.
fn closed() -> Problem {
    Problem::of_kind(
        StatusCode::CONFLICT,
        "scenario-closed",
        "this scenario is closed: it takes no more participants",
    )
}

/// A session of a computed scenario: stored with its first step under
/// the current version of the prior.
async fn start_computed(
    state: &AppState,
    head: &ScenarioHead,
    of: &SessionOf,
    joined: Joined<'_>,
    session_key: &IssuedKey,
    text: &str,
    key: Option<IdempotencyKey<'_>>,
) -> Result<Created, Problem> {
    let scenario = &of.scenario;
    let mut planned = Vec::with_capacity(head.names.len());
    for (i, name) in head.names.iter().enumerate() {
        let learns = head.conditions.learns(i, head.learn);
        let version = version_now(state, scenario, name, learns).await?;
        planned.push((
            version,
            version_planner(state, scenario, name, version).await?,
        ));
    }
    let id = uuid::Uuid::new_v4().to_string();
    let created_at = now_rfc3339();
    let starts = (planned.iter())
        .map(|(version, planner)| Started {
            status: planner.status,
            options: &planner.options,
            prior_version: *version,
            step: &planner.step,
            progress: planner.progress,
        })
        .collect();
    let new = NewSession {
        id: &id,
        created_at: &created_at,
        request: text,
        options: &head.options,
        warnings: &head.warnings,
        expires_at: head.participation.expires_at_millis(),
        kind: RowKind::Session,
        name: of.name.as_deref(),
        of_scenario: Some(ScenarioStart {
            scenario_id: scenario,
            conditions: &head.names,
            starts: Some(starts),
            assignment: head.assignment.clone(),
        }),
        joined,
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
    let inserted = match inserted {
        Err(e) if e.is_foreign_key_violation() => {
            // Deleted since its head was kept.
            state.versions.forget(scenario);
            return Err(not_found_at_scenario(Problem::not_found(format!(
                "no scenario {scenario:?}"
            ))));
        }
        other => other?,
    };
    if let Inserted::New { condition } = inserted {
        let (Some((version, planned)), Some(name)) =
            (planned.get(condition), head.names.get(condition))
        else {
            return Err(Problem::internal("a join was assigned to no condition"));
        };
        if planned.status == Status::Finished {
            super::refit::refit_soon(state, scenario);
        }
        let start = Start {
            planned,
            version: *version,
            condition: name,
        };
        let mut body = as_stored(&new, &start, &head.participation);
        body.session_key = Some(session_key.key.clone());
        return Ok(Created {
            body,
            rejoined: false,
        });
    }
    existing(state, inserted).await
}

/// Where a new session started: its condition, the version of its prior,
/// and that version's planner.
struct Start<'a> {
    planned: &'a VersionPlanner,
    version: i64,
    condition: &'a str,
}

/// The body of a session just stored from `new`, without reading it back.
fn as_stored(new: &NewSession<'_>, start: &Start<'_>, rules: &Participation) -> SessionBody {
    let Start {
        planned,
        version,
        condition,
    } = *start;
    let record = SessionRecord {
        id: new.id.to_owned(),
        status: planned.status,
        created_at: new.created_at.to_owned(),
        progress: planned.progress,
        options: planned.options.clone(),
        answers: Vec::new(),
        failure: None,
        warnings: new.warnings.to_vec(),
        expires_at: new.expires_at.map(rfc3339_of_millis),
        scenario: new.of_scenario.as_ref().map(|o| o.scenario_id.to_owned()),
        prior_version: Some(version),
        condition: Some(condition.to_owned()),
        completion: completion(Some(rules), planned.status, new.joined.participant, new.id),
        show_drawing: rules.shows_drawing(),
    };
    let results = Some(planned.planner.words.results().clone());
    SessionBody::assemble(record, results, Some(planned.step_view.clone()))
}

/// What a join that stored no new session answers: the session it names
/// (with a new key), or the refusal.
async fn existing(state: &AppState, inserted: Inserted) -> Result<Created, Problem> {
    let (id, rejoined) = match inserted {
        Inserted::Repeat(id) => (id, false),
        Inserted::Rejoined(id) => (id, true),
        Inserted::KeyReused => return Err(key_reused("session")),
        Inserted::Full => return Err(full(state)),
        Inserted::Closed => return Err(closed()),
        Inserted::ScenarioFull => return Err(scenario_full()),
        Inserted::New { .. } => {
            return Err(Problem::internal(
                "a new session was taken for one stored before",
            ))
        }
    };
    let key = another_key(state, &id).await?;
    let (row, answers) = super::load::load(state, &SessionId::parse(&id)?).await?;
    let mut body = body_of(state, &row, &answers, None).await?;
    body.session_key = Some(key.key);
    Ok(Created { body, rejoined })
}

/// A session of a scenario that is still computing: stored `queued`, it
/// follows the scenario until the scenario's computation ends.
#[allow(clippy::too_many_arguments)]
async fn wait_for(
    state: &AppState,
    scenario: &SessionRow,
    head: &ScenarioHead,
    of: &SessionOf,
    joined: Joined<'_>,
    session_key: &IssuedKey,
    text: &str,
    key: Option<IdempotencyKey<'_>>,
) -> Result<Created, Problem> {
    let id = uuid::Uuid::new_v4().to_string();
    let new = NewSession {
        id: &id,
        created_at: &now_rfc3339(),
        request: text,
        options: &scenario.options.0,
        warnings: &scenario.warnings.0,
        expires_at: scenario.expires_at,
        kind: RowKind::Session,
        name: of.name.as_deref(),
        of_scenario: Some(ScenarioStart {
            scenario_id: &scenario.id,
            conditions: &head.names,
            starts: None,
            assignment: head.assignment.clone(),
        }),
        joined,
        secret: None,
        key: Some(NewKey {
            digest: &session_key.digest,
            kind: KeyKind::Session,
        }),
    };
    let inserted = (state.store)
        .insert(&new, state.settings.max_sessions, key.as_ref())
        .await?;
    if !matches!(inserted, Inserted::New { .. }) {
        return existing(state, inserted).await;
    }
    let (row, answers) = super::load::load(state, &SessionId::parse(&id)?).await?;
    let mut body = body_of(state, &row, &answers, None).await?;
    body.session_key = Some(session_key.key.clone());
    Ok(Created {
        body,
        rejoined: false,
    })
}
