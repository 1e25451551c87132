//! Who may do what: every route tried with every kind of key (a table of
//! route × key → status), a participant trying what is not theirs, joining
//! again, a replaced join key, consent, and keys never stored as given.

use std::collections::BTreeSet;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use implicit_goals::api::ROUTES;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};
use tower::ServiceExt;

use crate::harness::{on_both_stores, spawn_app_with, Store, TestApp, TestResponse};

on_both_stores!(
    every_route_answers_each_kind_of_key_as_its_table_says,
    a_participant_who_joins_again_gets_the_same_session,
    a_replaced_join_key_opens_nothing_and_sessions_keep_theirs,
    a_scenario_with_consent_text_takes_only_consenting_joins,
    without_a_token_no_key_is_the_operator_and_keys_still_bind,
);

const TOKEN: &str = "the-operator's-token";

/// A kind of key a request may carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    None,
    Unknown,
    Operator,
    /// The join key of the scenario the route is about.
    Join,
    /// The join key of another scenario.
    OtherJoin,
    /// The key of the session the route is about.
    Own,
    /// The key of another session of the same scenario.
    OtherSession,
}

/// What a route gives a key: through to the handler (`Open`, whatever
/// the handler then answers) or the status that refuses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Open,
    Refused(StatusCode),
}

/// Which keys a route lets through: the operator always; these others.
fn opened_by(method: &str, template: &str) -> &'static [Key] {
    match (method, template) {
        ("post", "/v1/sessions") => &[Key::Join],
        ("get", "/v1/sessions/{id}")
        | ("get", "/v1/sessions/{id}/query")
        | ("get", "/v1/sessions/{id}/questions")
        | ("get", "/v1/sessions/{id}/policy")
        | ("get", "/v1/sessions/{id}/events")
        | ("post", "/v1/sessions/{id}/answers")
        | ("put", "/v1/sessions/{id}/answers/{state}")
        | ("delete", "/v1/sessions/{id}/answers/{state}") => &[Key::Own],
        ("get", "/v1/scenarios/{id}/join") => &[Key::Join],
        _ => &[],
    }
}

/// The status a key gets at a `/v1` route.
fn expected(method: &str, template: &str, key: Key) -> Outcome {
    match key {
        Key::None | Key::Unknown => Outcome::Refused(StatusCode::UNAUTHORIZED),
        Key::Operator => Outcome::Open,
        key if opened_by(method, template).contains(&key) => Outcome::Open,
        _ => Outcome::Refused(StatusCode::FORBIDDEN),
    }
}

/// What the table is tried on: a computed scenario with two joined
/// sessions, another scenario, and the keys of each.
struct World {
    scenario: String,
    session: String,
    keys: Vec<(Key, Option<String>)>,
}

async fn call(
    app: &TestApp,
    method: Method,
    path: &str,
    key: Option<&str>,
    body: Option<&Value>,
) -> TestResponse {
    let authorization = key.map(|k| format!("Bearer {k}"));
    let mut headers = vec![("content-type", "application/json")];
    if let Some(value) = &authorization {
        headers.push(("authorization", value));
    }
    let bytes = body.map_or_else(Vec::new, |b| serde_json::to_vec(b).unwrap());
    app.send_with(method, path, &headers, bytes).await
}

/// A post as the operator: with the token, or with no key where the
/// service has none.
async fn operator_post(app: &TestApp, path: &str, body: &Value) -> TestResponse {
    let token = app.state.settings.api_token.clone();
    call(app, Method::POST, path, token.as_deref(), Some(body)).await
}

/// A computed scenario of the museum (with `extra` fields); its id and
/// join key.
async fn scenario(app: &TestApp, extra: Value) -> (String, String) {
    let mut body = museum();
    body.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    let created = operator_post(app, "/v1/scenarios", &body).await;
    assert_eq!(created.status, StatusCode::ACCEPTED, "{}", created.text);
    let id = created.json()["id"].as_str().unwrap().to_owned();
    let key = created.json()["join_key"].as_str().unwrap().to_owned();
    assert_eq!(
        created.json()["join_path"],
        json!(format!("/#/join/{id}/{key}"))
    );
    while let implicit_goals::runtime::worker::RunOnce::Computed(_) =
        implicit_goals::runtime::worker::run_once(&app.state)
            .await
            .unwrap()
    {}
    (id, key)
}

/// Joins `scenario` with `key`; the response.
async fn join(app: &TestApp, scenario: &str, key: &str, extra: Value) -> TestResponse {
    let mut body = json!({"scenario": scenario});
    body.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    call(app, Method::POST, "/v1/sessions", Some(key), Some(&body)).await
}

async fn world(app: &TestApp) -> World {
    let (scenario, join_key) = scenario(app, json!({})).await;
    let (_, other_join) = scenario_of_another(app).await;
    let own = join(app, &scenario, &join_key, json!({})).await;
    assert_eq!(own.status, StatusCode::CREATED, "{}", own.text);
    let other = join(app, &scenario, &join_key, json!({})).await;
    let key_of = |r: &TestResponse| r.json()["session_key"].as_str().unwrap().to_owned();
    World {
        session: own.json()["id"].as_str().unwrap().to_owned(),
        keys: vec![
            (Key::None, None),
            (
                Key::Unknown,
                Some("no-such-key-0123456789abcdefghijklmnopq".into()),
            ),
            (Key::Operator, Some(TOKEN.into())),
            (Key::Join, Some(join_key)),
            (Key::OtherJoin, Some(other_join)),
            (Key::Own, Some(key_of(&own))),
            (Key::OtherSession, Some(key_of(&other))),
        ],
        scenario,
    }
}

async fn scenario_of_another(app: &TestApp) -> (String, String) {
    scenario(app, json!({"name": "another"})).await
}

/// A request to `template` that its handler can answer without changing
/// what the other rows need, and without holding the response open.
fn request_for(method: &str, template: &str, world: &World) -> (Method, String, Option<Value>) {
    let path = template
        .replace(
            "/v1/sessions/{id}",
            &format!("/v1/sessions/{}", world.session),
        )
        .replace(
            "/v1/scenarios/{id}",
            &format!("/v1/scenarios/{}", world.scenario),
        )
        // Not a candidate: a 404 from the handler, nothing changed.
        .replace("{state}", "nowhere");
    let body = match (method, template) {
        ("post", "/v1/sessions") => Some(json!({"scenario": world.scenario})),
        ("post", "/v1/sessions/{id}/answers") => {
            // Not a candidate: a 422 from the handler, nothing stored.
            Some(json!({"state": "nowhere", "is_subgoal": true}))
        }
        ("post", "/v1/scenarios") => Some(json!({"robot": {}, "humans": []})),
        ("put", _) => Some(json!({"is_subgoal": true})),
        ("post", _) => Some(json!({})),
        _ => None,
    };
    let method = Method::from_bytes(method.to_ascii_uppercase().as_bytes()).unwrap();
    (method, path, body)
}

/// Routes whose open answer would end what later rows try, or would
/// stay open: tried with refused keys only, and with the operator last.
fn last(method: &str, template: &str) -> bool {
    matches!(
        (method, template),
        ("delete", _) | ("post", "/v1/scenarios/{id}/join-key")
    ) || template.ends_with("/events")
}

async fn every_route_answers_each_kind_of_key_as_its_table_says(store: Store) {
    let settings = Settings {
        api_token: Some(TOKEN.into()),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let world = world(&app).await;
    let routes: Vec<(&str, &str)> = ROUTES
        .iter()
        .copied()
        .filter(|(_, template)| template.starts_with("/v1/") || *template == "/metrics")
        .collect();
    assert!(routes.len() >= 18, "{routes:?}");
    let mut failures = Vec::new();
    let mut tried = BTreeSet::new();
    for (method, template) in &routes {
        for (key, value) in &world.keys {
            let want = expected(method, template, *key);
            if want == Outcome::Open && last(method, template) {
                continue;
            }
            let (verb, path, body) = request_for(method, template, &world);
            let response = call(&app, verb, &path, value.as_deref(), body.as_ref()).await;
            let got = match response.status {
                s @ (StatusCode::UNAUTHORIZED | StatusCode::FORBIDDEN) => Outcome::Refused(s),
                _ => Outcome::Open,
            };
            if got != want {
                failures.push(format!(
                    "{method} {template} with {key:?}: {} (wanted {want:?}): {}",
                    response.status, response.text
                ));
            }
            if let Outcome::Refused(status) = got {
                let problem = response.json();
                let kind = if status == StatusCode::FORBIDDEN {
                    "urn:implicit-goals:problem:forbidden"
                } else {
                    "urn:implicit-goals:problem:unauthorized"
                };
                assert_eq!(problem["type"], kind, "{method} {template} {key:?}");
                if status == StatusCode::UNAUTHORIZED {
                    assert_eq!(response.headers["www-authenticate"], "Bearer");
                }
            }
            tried.insert((*key, *method, *template));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // A refusal says what the key is for.
    let join_key = world.keys[3].1.clone().unwrap();
    let refused = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{}/sessions", world.scenario),
        Some(&join_key),
        None,
    )
    .await;
    assert!(
        refused.json()["detail"]
            .as_str()
            .unwrap()
            .contains("join key of scenario"),
        "{}",
        refused.text
    );
    // MCP is the operator's alone.
    for (key, value) in &world.keys {
        let status = mcp_status(&app, value.as_deref()).await;
        let want = match key {
            Key::None | Key::Unknown => StatusCode::UNAUTHORIZED,
            Key::Operator => status,
            _ => StatusCode::FORBIDDEN,
        };
        assert_eq!(status, want, "/mcp with {key:?}");
        assert!(
            *key != Key::Operator || !matches!(status.as_u16(), 401 | 403),
            "/mcp with the token: {status}"
        );
    }
    // The operator's destructive routes, last: they answer.
    let delete_session = format!("/v1/sessions/{}", world.session);
    let deleted = call(&app, Method::DELETE, &delete_session, Some(TOKEN), None).await;
    assert_eq!(deleted.status, StatusCode::NO_CONTENT);
    let path = format!("/v1/scenarios/{}/join-key", world.scenario);
    let replaced = call(&app, Method::POST, &path, Some(TOKEN), None).await;
    assert_eq!(replaced.status, StatusCode::OK, "{}", replaced.text);
    let path = format!("/v1/scenarios/{}", world.scenario);
    let deleted = call(&app, Method::DELETE, &path, Some(TOKEN), None).await;
    assert_eq!(deleted.status, StatusCode::NO_CONTENT);
    // What is open to everyone stays open to every key.
    for path in [
        "/healthz",
        "/readyz",
        "/openapi.yaml",
        "/",
        "/assets/app.js",
    ] {
        for (key, value) in &world.keys {
            let response = call(&app, Method::GET, path, value.as_deref(), None).await;
            assert_eq!(response.status, StatusCode::OK, "{path} with {key:?}");
        }
    }
}

/// The status of an MCP `initialize` over `/mcp` with `key`.
async fn mcp_status(app: &TestApp, key: Option<&str>) -> StatusCode {
    let initialize = json!({
        "jsonrpc": "2.0", "id": 1, "method": "initialize",
        "params": {"protocolVersion": "2025-03-26", "capabilities": {},
                   "clientInfo": {"name": "keys-test", "version": "1"}}
    });
    let mut request = Request::builder()
        .method(Method::POST)
        .uri("/mcp")
        .header("content-type", "application/json")
        .header("accept", "application/json, text/event-stream");
    if let Some(key) = key {
        request = request.header("authorization", format!("Bearer {key}"));
    }
    let body = Body::from(serde_json::to_vec(&initialize).unwrap());
    let response = app
        .router
        .clone()
        .oneshot(request.body(body).unwrap())
        .await
        .unwrap();
    response.status()
}

async fn a_participant_who_joins_again_gets_the_same_session(store: Store) {
    let settings = Settings {
        api_token: Some(TOKEN.into()),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let (id, join_key) = scenario(&app, json!({})).await;
    let who = json!({"participant": "PROLIFIC-5f1a", "attributes": {"STUDY_ID": "s-1"}});
    let first = join(&app, &id, &join_key, who.clone()).await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.text);
    let session = first.json()["id"].as_str().unwrap().to_owned();
    let first_key = first.json()["session_key"].as_str().unwrap().to_owned();
    let state = first.json()["next_query"]["state"]
        .as_str()
        .unwrap()
        .to_owned();
    let answers = format!("/v1/sessions/{session}/answers");
    let answered = call(
        &app,
        Method::POST,
        &answers,
        Some(&first_key),
        Some(&json!({"state": state, "is_subgoal": false})),
    )
    .await;
    assert_eq!(answered.status, StatusCode::OK, "{}", answered.text);
    let again = join(&app, &id, &join_key, who.clone()).await;
    assert_eq!(again.status, StatusCode::OK, "{}", again.text);
    assert_eq!(again.json()["id"], json!(session));
    assert_eq!(
        again.json()["answers"],
        json!([{"state": state, "is_subgoal": false}])
    );
    let second_key = again.json()["session_key"].as_str().unwrap().to_owned();
    assert_ne!(second_key, first_key);
    for key in [&first_key, &second_key] {
        let read = call(
            &app,
            Method::GET,
            &format!("/v1/sessions/{session}"),
            Some(key),
            None,
        )
        .await;
        assert_eq!(read.status, StatusCode::OK, "{}", read.text);
        assert!(
            read.json().get("session_key").is_none(),
            "a read carries no key"
        );
    }
    // Another id is another session; no id, a new one each time.
    let other = join(&app, &id, &join_key, json!({"participant": "PROLIFIC-77"})).await;
    assert_eq!(other.status, StatusCode::CREATED);
    assert_ne!(other.json()["id"], json!(session));
    let sessions: BTreeSet<String> = futures_collect(&app, &id, &join_key).await;
    assert_eq!(sessions.len(), 2, "joins without an id are new sessions");
    assert_eq!(
        app.count_rows("sessions WHERE participant = 'PROLIFIC-5f1a'")
            .await,
        1
    );
    // Neither key is stored as given: only their digests are.
    let text = if store == Store::Sqlite {
        let path = app.database.trim_start_matches("sqlite://").to_owned();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes.extend(std::fs::read(format!("{path}-wal")).unwrap_or_default());
        String::from_utf8_lossy(&bytes).into_owned()
    } else {
        // Every row of every table, as text.
        let pool = sqlx::PgPool::connect(&app.database).await.unwrap();
        let mut text = String::new();
        for table in [
            "sessions",
            "answers",
            "access_keys",
            "idempotency_keys",
            "scenario_priors",
        ] {
            let rows: Option<String> =
                sqlx::query_scalar(&format!("SELECT string_agg(t::text, ' ') FROM {table} t"))
                    .fetch_one(&pool)
                    .await
                    .unwrap();
            text.push_str(&rows.unwrap_or_default());
        }
        pool.close().await;
        text
    };
    assert!(text.contains("PROLIFIC-5f1a"), "the store was read");
    for key in [&join_key, &first_key, &second_key] {
        assert!(!text.contains(key.as_str()), "a key is stored as given");
    }
}

/// Two joins without a participant id: their session ids.
async fn futures_collect(app: &TestApp, id: &str, join_key: &str) -> BTreeSet<String> {
    let mut ids = BTreeSet::new();
    for _ in 0..2 {
        let joined = join(app, id, join_key, json!({})).await;
        assert_eq!(joined.status, StatusCode::CREATED, "{}", joined.text);
        ids.insert(joined.json()["id"].as_str().unwrap().to_owned());
    }
    ids
}

async fn a_replaced_join_key_opens_nothing_and_sessions_keep_theirs(store: Store) {
    let settings = Settings {
        api_token: Some(TOKEN.into()),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let (id, old) = scenario(&app, json!({})).await;
    let joined = join(&app, &id, &old, json!({})).await;
    let session = joined.json()["id"].as_str().unwrap().to_owned();
    let session_key = joined.json()["session_key"].as_str().unwrap().to_owned();
    let replaced = call(
        &app,
        Method::POST,
        &format!("/v1/scenarios/{id}/join-key"),
        Some(TOKEN),
        None,
    )
    .await;
    assert_eq!(replaced.status, StatusCode::OK, "{}", replaced.text);
    let new = replaced.json()["join_key"].as_str().unwrap().to_owned();
    assert_ne!(new, old);
    assert_eq!(
        replaced.json()["join_path"],
        json!(format!("/#/join/{id}/{new}"))
    );
    let read = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}"),
        Some(TOKEN),
        None,
    )
    .await;
    assert_eq!(
        read.json()["join_key"],
        json!(new),
        "the operator's read shows the new one"
    );
    assert_eq!(
        join(&app, &id, &old, json!({})).await.status,
        StatusCode::UNAUTHORIZED
    );
    let view = format!("/v1/scenarios/{id}/join");
    assert_eq!(
        call(&app, Method::GET, &view, Some(&old), None)
            .await
            .status,
        StatusCode::UNAUTHORIZED
    );
    let seen = call(&app, Method::GET, &view, Some(&new), None).await;
    assert_eq!(seen.status, StatusCode::OK, "{}", seen.text);
    let keys: BTreeSet<&str> = seen
        .json()
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(
        keys,
        BTreeSet::from(["id", "name", "status", "intro", "consent", "accepting"])
    );
    assert_eq!(
        join(&app, &id, &new, json!({})).await.status,
        StatusCode::CREATED
    );
    let own = call(
        &app,
        Method::GET,
        &format!("/v1/sessions/{session}"),
        Some(&session_key),
        None,
    )
    .await;
    assert_eq!(
        own.status,
        StatusCode::OK,
        "a session's key outlives the join key"
    );
}

async fn a_scenario_with_consent_text_takes_only_consenting_joins(store: Store) {
    let settings = Settings {
        api_token: Some(TOKEN.into()),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let text = "I agree that my answers are kept for this study.";
    let (id, key) = scenario(&app, json!({"intro": "Plan a walk.", "consent": text})).await;
    let view = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/join"),
        Some(&key),
        None,
    )
    .await;
    assert_eq!(view.json()["consent"], json!(text));
    assert_eq!(view.json()["intro"], json!("Plan a walk."));
    assert_eq!(view.json()["accepting"], json!(true));
    for refused in [json!({}), json!({"consent": false})] {
        let response = join(&app, &id, &key, refused).await;
        assert_eq!(
            response.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{}",
            response.text
        );
        assert_eq!(response.json()["errors"][0]["pointer"], "/consent");
    }
    let taken = join(&app, &id, &key, json!({"consent": true})).await;
    assert_eq!(taken.status, StatusCode::CREATED, "{}", taken.text);
    assert_eq!(
        app.count_rows("sessions WHERE consented_at IS NOT NULL")
            .await,
        1
    );
}

async fn without_a_token_no_key_is_the_operator_and_keys_still_bind(store: Store) {
    let app = spawn_app_with(store, Settings::default(), false).await;
    let (id, key) = scenario(&app, json!({})).await;
    let read = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}"),
        None,
        None,
    )
    .await;
    assert_eq!(
        read.status,
        StatusCode::OK,
        "without a token, no key is the operator"
    );
    let with_join_key = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}"),
        Some(&key),
        None,
    )
    .await;
    assert_eq!(
        with_join_key.status,
        StatusCode::FORBIDDEN,
        "{}",
        with_join_key.text
    );
    let joined = join(&app, &id, &key, json!({})).await;
    assert_eq!(joined.status, StatusCode::CREATED);
    let session_key = joined.json()["session_key"].as_str().unwrap().to_owned();
    let listed = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions"),
        Some(&session_key),
        None,
    )
    .await;
    assert_eq!(listed.status, StatusCode::FORBIDDEN);
    let deleted = call(
        &app,
        Method::DELETE,
        &format!("/v1/scenarios/{id}"),
        Some(&session_key),
        None,
    )
    .await;
    assert_eq!(deleted.status, StatusCode::FORBIDDEN);
}
