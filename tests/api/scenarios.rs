//! Scenarios: one task computed once and asked of many people. A scenario
//! is read, waited on, tagged and deleted like a session; its sessions
//! start computed and ask exactly what a session of the same models asks;
//! its finished sessions are its study data (NDJSON or CSV, in pages), its
//! stats a recount of them; with `learn` its prior is refitted from them.
//!
//! The behaviour is checked here through the router directly (`call`), so
//! that a gap in `openapi.yaml` cannot hide it; whether the scenario
//! routes' responses fit `openapi.yaml` is a test of its own
//! (`scenario_responses_fit_the_openapi_document`), through the checking
//! harness.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::Duration;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use http_body_util::BodyExt;
use implicit_goals::runtime::worker::{run_once, RunOnce};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};
use tower::ServiceExt;

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store, TestApp, TestResponse};

on_both_stores!(
    a_scenario_is_computed_once_and_read_like_a_session,
    sessions_of_a_computed_scenario_start_computed,
    sessions_of_a_computing_scenario_follow_it,
    sessions_name_a_scenario_or_models_not_both,
    a_failed_scenario_refuses_new_sessions,
    a_scenario_s_sessions_ask_what_fresh_sessions_ask,
    the_study_data_pages_through_every_finished_session_once,
    the_study_data_as_csv,
    volunteered_answers_are_not_questions,
    the_stats_are_a_recount_of_the_study_data,
    a_learning_scenario_fits_a_new_prior_version,
    without_learning_the_prior_stays_declared,
    deleting_a_session_removes_it_from_the_study,
    deleting_a_scenario_deletes_its_sessions,
    a_scenario_expires_only_when_it_says,
    answers_after_a_deletion_or_expiry_are_refused,
    bad_scenario_requests_point_at_the_field,
    idempotent_sessions_of_a_scenario,
    scenario_responses_fit_the_openapi_document,
);

// ---------------------------------------------------------------- helpers

/// A request through the real router, not checked against `openapi.yaml`.
async fn call(
    app: &TestApp,
    method: Method,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&Value>,
) -> TestResponse {
    let mut request = Request::builder().method(method).uri(path);
    if body.is_some() {
        request = request.header("content-type", "application/json");
    }
    for (name, value) in headers {
        request = request.header(*name, *value);
    }
    let bytes = body
        .map(|b| serde_json::to_vec(b).unwrap())
        .unwrap_or_default();
    let response = app
        .router
        .clone()
        .oneshot(request.body(Body::from(bytes)).unwrap())
        .await
        .expect("the router answers");
    let status = response.status();
    let headers = response.headers().clone();
    let content_type = headers
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_owned();
    let body = response
        .into_body()
        .collect()
        .await
        .unwrap()
        .to_bytes()
        .to_vec();
    let text = String::from_utf8_lossy(&body).into_owned();
    let json = serde_json::from_slice(&body).ok();
    TestResponse {
        status,
        content_type,
        headers,
        body,
        text,
        json,
    }
}

async fn get(app: &TestApp, path: &str) -> TestResponse {
    call(app, Method::GET, path, &[], None).await
}

async fn post(app: &TestApp, path: &str, body: &Value) -> TestResponse {
    call(app, Method::POST, path, &[], Some(body)).await
}

async fn delete(app: &TestApp, path: &str) -> TestResponse {
    call(app, Method::DELETE, path, &[], None).await
}

/// Computes whatever is queued, here and now (the apps have no worker).
async fn compute(app: &TestApp) {
    while let RunOnce::Computed(_) = run_once(&app.state).await.expect("the store works") {}
}

/// Posts a scenario; its id.
async fn create_scenario(app: &TestApp, body: &Value) -> String {
    let response = post(app, "/v1/scenarios", body).await;
    assert_eq!(response.status, StatusCode::ACCEPTED, "{}", response.text);
    response.json()["id"].as_str().unwrap().to_owned()
}

/// The scenario, read.
async fn scenario(app: &TestApp, id: &str) -> Value {
    let response = get(app, &format!("/v1/scenarios/{id}")).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    response.json().clone()
}

/// A scenario of `body`, computed.
async fn computed_scenario(app: &TestApp, body: &Value) -> (String, Value) {
    let id = create_scenario(app, body).await;
    compute(app).await;
    let read = scenario(app, &id).await;
    assert!(
        read["status"] == "awaiting_answer" || read["status"] == "finished",
        "{read}"
    );
    (id, read)
}

/// Starts a session of a computed scenario: `201`, already computed.
/// A session of `scenario`, started: its body as a read gives it, without
/// the key only its creation carries.
async fn start(app: &TestApp, scenario: &str) -> Value {
    let response = post(app, "/v1/sessions", &json!({"scenario": scenario})).await;
    assert_eq!(response.status, StatusCode::CREATED, "{}", response.text);
    without_key(response.json())
}

/// A created session's body without its `session_key` (after checking it
/// has one).
fn without_key(created: &Value) -> Value {
    let mut body = created.clone();
    let key = body.as_object_mut().unwrap().remove("session_key");
    assert!(
        key.is_some_and(|k| k.is_string()),
        "no session_key in {created}"
    );
    body
}

/// A session, read.
async fn session(app: &TestApp, id: &str) -> Value {
    let response = get(app, &format!("/v1/sessions/{id}")).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    response.json().clone()
}

/// A from-scratch session of `body`, computed.
async fn fresh_session(app: &TestApp, body: &Value) -> Value {
    let response = post(app, "/v1/sessions", body).await;
    assert_eq!(response.status, StatusCode::ACCEPTED, "{}", response.text);
    let id = response.json()["id"].as_str().unwrap().to_owned();
    compute(app).await;
    let read = session(app, &id).await;
    assert_eq!(read["status"], "awaiting_answer", "{read}");
    read
}

async fn answer(app: &TestApp, id: &str, state: &str, yes: bool) -> Value {
    let response = post(
        app,
        &format!("/v1/sessions/{id}/answers"),
        &json!({"state": state, "is_subgoal": yes}),
    )
    .await;
    assert_eq!(
        response.status,
        StatusCode::OK,
        "{state}: {}",
        response.text
    );
    response.json().clone()
}

fn id_of(body: &Value) -> String {
    body["id"].as_str().unwrap().to_owned()
}

/// How a person answers the `i`th question, about `state`.
type Pattern = fn(usize, &str) -> bool;

/// Any way of answering, a [`Pattern`] or a seeded one.
type Answering<'a> = &'a dyn Fn(usize, &str) -> bool;

fn all_yes(_: usize, _: &str) -> bool {
    true
}

fn all_no(_: usize, _: &str) -> bool {
    false
}

fn alternating(i: usize, _: &str) -> bool {
    i.is_multiple_of(2)
}

/// Seeded pseudo-random answers: a hash of the seed, the question's index
/// and its state.
fn seeded(seed: u64) -> impl Fn(usize, &str) -> bool {
    move |i, state| {
        let mut h = seed ^ 0x9e37_79b9_7f4a_7c15 ^ (i as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        for byte in state.bytes() {
            h = (h ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
        h ^= h >> 31;
        h = h.wrapping_mul(0x94d0_49bb_1331_11eb);
        (h >> 29) & 1 == 1
    }
}

/// What we sent a session: each answer and whether it answered the
/// question asked then.
#[derive(Debug, Clone, Default)]
struct Sent {
    answers: Vec<(String, bool, bool)>,
}

/// Answers a session's questions with `pattern` until it is finished;
/// what was sent.
async fn drive(app: &TestApp, id: &str, pattern: Answering<'_>) -> Sent {
    let mut sent = Sent::default();
    for i in 0..100 {
        let now = session(app, id).await;
        if now["status"] == "finished" {
            return sent;
        }
        assert_eq!(now["status"], "awaiting_answer", "{now}");
        let state = now["next_query"]["state"].as_str().unwrap().to_owned();
        let yes = pattern(i, &state);
        answer(app, id, &state, yes).await;
        sent.answers.push((state, yes, true));
    }
    panic!("session {id} asked more than 100 questions");
}

/// A session body less what differs between two sessions of the same
/// models.
fn comparable(body: &Value) -> serde_json::Map<String, Value> {
    let mut map = body.as_object().unwrap().clone();
    for field in [
        "id",
        "created_at",
        "expires_at",
        "scenario",
        "prior_version",
        "session_key",
    ] {
        map.remove(field);
    }
    map
}

/// Asserts two session bodies agree field by field (but for their ids,
/// times and scenario).
fn assert_same_session(of_scenario: &Value, fresh: &Value, context: &str) {
    let mut differences = Vec::new();
    note_differences(of_scenario, fresh, context, &mut differences);
    assert!(differences.is_empty(), "{}", differences.join("\n"));
}

/// Notes where two session bodies differ (but for their ids, times and
/// scenario), one line per field.
fn note_differences(of_scenario: &Value, fresh: &Value, context: &str, out: &mut Vec<String>) {
    let (a, b) = (comparable(of_scenario), comparable(fresh));
    let fields: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    for field in fields {
        if a.get(field) != b.get(field) {
            out.push(format!(
                "{context}: `{field}` differs: the scenario's session has {}, the fresh one {}",
                a.get(field).map_or("nothing".into(), Value::to_string),
                b.get(field).map_or("nothing".into(), Value::to_string),
            ));
        }
    }
}

/// Every finished session of a scenario as NDJSON rows, following `Link`
/// with pages of `limit`.
async fn study(app: &TestApp, scenario: &str, limit: usize) -> Vec<Value> {
    let mut path = format!("/v1/scenarios/{scenario}/sessions?limit={limit}");
    let mut rows = Vec::new();
    for _ in 0..1000 {
        let page = get(app, &path).await;
        assert_eq!(page.status, StatusCode::OK, "{path}: {}", page.text);
        assert!(
            page.content_type.starts_with("application/x-ndjson"),
            "{}",
            page.content_type
        );
        let these: Vec<Value> = page
            .text
            .lines()
            .filter(|l| !l.is_empty())
            .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
            .collect();
        assert!(
            these.len() <= limit,
            "a page of {limit} holds {}",
            these.len()
        );
        let link = page
            .headers
            .get("link")
            .map(|v| v.to_str().unwrap().to_owned());
        if these.len() < limit {
            assert!(
                link.is_none(),
                "a page that is not full has a next: {link:?}"
            );
        }
        rows.extend(these);
        match link {
            None => return rows,
            Some(link) => {
                assert!(link.ends_with("; rel=\"next\""), "{link}");
                let target = link
                    .strip_prefix('<')
                    .and_then(|l| l.split_once('>'))
                    .map(|(t, _)| t.to_owned())
                    .unwrap_or_else(|| panic!("a Link with no target: {link}"));
                path = target;
            }
        }
    }
    panic!("the study data did not end");
}

fn candidate_ids(body: &Value) -> Vec<String> {
    body["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["state"].as_str().unwrap().to_owned())
        .collect()
}

/// The current prior of a scenario, polled until its version is `version`
/// (fitted in the background), or the last one read after about 5 s.
async fn prior_reaching(app: &TestApp, scenario: &str, version: i64) -> Value {
    let mut last = Value::Null;
    for _ in 0..250 {
        let response = get(app, &format!("/v1/scenarios/{scenario}/prior")).await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.text);
        last = response.json().clone();
        if last["version"] == version {
            return last;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    last
}

/// Asserts `prior` is the declared one: version 0, one class of weight 1
/// whose `p` is `declared` for every candidate, no fit.
fn assert_declared_prior(prior: &Value, candidates: &[String], declared: &HashMap<&str, f64>) {
    assert_eq!(prior["version"], 0, "{prior}");
    assert_eq!(prior["sessions_used"], 0, "{prior}");
    assert!(prior["log_likelihood"].is_null(), "{prior}");
    assert!(prior["bic"].is_null(), "{prior}");
    let classes = prior["classes"].as_array().unwrap();
    assert_eq!(classes.len(), 1, "{prior}");
    assert_eq!(classes[0]["weight"].as_f64(), Some(1.0), "{prior}");
    let p = classes[0]["p"].as_object().unwrap();
    let keys: BTreeSet<&str> = p.keys().map(String::as_str).collect();
    let expected: BTreeSet<&str> = candidates.iter().map(String::as_str).collect();
    assert_eq!(keys, expected, "{prior}");
    for candidate in candidates {
        let want = declared.get(candidate.as_str()).copied().unwrap_or(0.5);
        let got = p[candidate].as_f64().unwrap();
        assert!(
            (got - want).abs() < 1e-12,
            "p[{candidate}] = {got}, declared {want}"
        );
    }
}

// ------------------------------------------------------------------ tests

async fn a_scenario_is_computed_once_and_read_like_a_session(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["name"] = json!("museum visits");
    let created = post(&app, "/v1/scenarios", &body).await;
    assert_eq!(created.status, StatusCode::ACCEPTED, "{}", created.text);
    let id = id_of(created.json());
    assert_eq!(
        created.headers["location"],
        format!("/v1/scenarios/{id}").as_str()
    );
    let queued = created.json();
    assert_eq!(queued["status"], "queued");
    assert_eq!(queued["name"], "museum visits");
    assert_eq!(queued["learn"], false);
    for field in [
        "candidates",
        "unachievable",
        "maximal_sets",
        "expected_cost",
        "failure",
    ] {
        assert!(
            queued[field].is_null(),
            "{field} is known before computing: {queued}"
        );
    }
    assert_eq!(queued["stats"]["sessions"], 0);
    assert_eq!(queued["stats"]["finished"], 0);
    assert!(queued["created_at"].is_string(), "{queued}");
    assert!(
        queued["expires_at"].is_null(),
        "a scenario never expires unless it says: {queued}"
    );

    // Held while it computes, answered once it is computed.
    let waiting = async { get(&app, &format!("/v1/scenarios/{id}?wait=5")).await };
    let computing = app.compute_after(Duration::from_millis(200));
    let (held, ()) = tokio::join!(waiting, computing);
    assert_eq!(held.status, StatusCode::OK, "{}", held.text);
    assert_eq!(held.json()["status"], "awaiting_answer", "{}", held.text);
    let read = scenario(&app, &id).await;
    assert_eq!(read["id"], json!(id));
    assert_eq!(read["name"], "museum visits");
    assert!(read["progress"].is_object(), "{read}");

    // What a session of the same models computes.
    let fresh = fresh_session(&app, &museum()).await;
    for field in [
        "options",
        "candidates",
        "unachievable",
        "maximal_sets",
        "expected_cost",
        "warnings",
    ] {
        assert_eq!(
            read[field], fresh[field],
            "`{field}` differs from a session's"
        );
    }
    let candidates = candidate_ids(&read);
    assert_eq!(candidates.len(), 4, "{read}");
    assert_declared_prior(&read["prior"], &candidates, &HashMap::new());
    let stats = &read["stats"];
    assert_eq!(stats["sessions"], 0);
    assert_eq!(stats["finished"], 0);
    assert!(stats["questions"]["mean"].is_null(), "{stats}");
    assert!(stats["questions"]["sd"].is_null(), "{stats}");
    assert_eq!(stats["questions"]["counts"], json!({}));
    assert_eq!(stats["outcomes"], json!({"achievable": 0, "infeasible": 0}));
    let tallies: Vec<Value> = candidates
        .iter()
        .map(|c| json!({"state": c, "asked": 0, "confirmed": 0, "denied": 0}))
        .collect();
    assert_eq!(stats["candidates"], json!(tallies));

    // Computed once: nothing is queued any more.
    assert!(matches!(
        run_once(&app.state).await.unwrap(),
        RunOnce::NothingQueued
    ));

    // Entity tags.
    let tagged = get(&app, &format!("/v1/scenarios/{id}")).await;
    let tag = tagged.headers["etag"].to_str().unwrap().to_owned();
    let unchanged = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}"),
        &[("if-none-match", tag.as_str())],
        None,
    )
    .await;
    assert_eq!(
        unchanged.status,
        StatusCode::NOT_MODIFIED,
        "{}",
        unchanged.text
    );
    assert!(unchanged.body.is_empty());
    let other = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}"),
        &[("if-none-match", "\"not-the-tag\"")],
        None,
    )
    .await;
    assert_eq!(other.status, StatusCode::OK);

    // Scenario ids and session ids are not each other's.
    let unknown = get(&app, "/v1/scenarios/0123456789abcdef0123456789abcdef").await;
    assert_eq!(unknown.status, StatusCode::NOT_FOUND, "{}", unknown.text);
    assert!(unknown.content_type.starts_with("application/problem+json"));
    let as_session = get(&app, &format!("/v1/sessions/{id}")).await;
    assert_eq!(
        as_session.status,
        StatusCode::NOT_FOUND,
        "{}",
        as_session.text
    );
    let fresh_id = id_of(&fresh);
    let as_scenario = get(&app, &format!("/v1/scenarios/{fresh_id}")).await;
    assert_eq!(
        as_scenario.status,
        StatusCode::NOT_FOUND,
        "{}",
        as_scenario.text
    );
    assert_eq!(
        delete(&app, &format!("/v1/scenarios/{fresh_id}"))
            .await
            .status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(session(&app, &fresh_id).await["status"], "awaiting_answer");
}

async fn sessions_of_a_computed_scenario_start_computed(store: Store) {
    let app = spawn_app(store).await;
    let (id, read) = computed_scenario(&app, &museum()).await;
    let response = post(
        &app,
        "/v1/sessions",
        &json!({"scenario": id, "name": "visitor 1"}),
    )
    .await;
    assert_eq!(response.status, StatusCode::CREATED, "{}", response.text);
    let started = without_key(response.json());
    let session_id = id_of(&started);
    let before = get(&app, &format!("/v1/scenarios/{id}")).await;
    let tag = before.headers["etag"].to_str().unwrap().to_owned();
    assert_ne!(session_id, id);
    assert_eq!(started["status"], "awaiting_answer", "{started}");
    assert_eq!(started["scenario"], json!(id));
    assert_eq!(started["prior_version"], 0);
    assert!(started["next_query"]["state"].is_string(), "{started}");
    assert_eq!(started["candidates"], read["candidates"]);
    assert_eq!(started["expected_cost"], read["expected_cost"]);
    // It computes nothing of its own.
    assert!(matches!(
        run_once(&app.state).await.unwrap(),
        RunOnce::NothingQueued
    ));
    assert_eq!(session(&app, &session_id).await, started);
    // Queries, answers and the policy as for any session.
    let query = get(&app, &format!("/v1/sessions/{session_id}/query")).await;
    assert_eq!(query.status, StatusCode::OK, "{}", query.text);
    assert_eq!(query.json()["state"], started["next_query"]["state"]);
    drive(&app, &session_id, &all_yes).await;
    let policy = get(&app, &format!("/v1/sessions/{session_id}/policy")).await;
    assert_eq!(policy.status, StatusCode::OK, "{}", policy.text);
    assert_eq!(policy.json(), &session(&app, &session_id).await["outcome"]);
    // The scenario counts it, and its entity tag moves on.
    let changed = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}"),
        &[("if-none-match", tag.as_str())],
        None,
    )
    .await;
    assert_eq!(
        changed.status,
        StatusCode::OK,
        "the tag did not change with the stats"
    );
    assert_ne!(changed.headers["etag"].to_str().unwrap(), tag);
    let read = scenario(&app, &id).await;
    assert_eq!(read["stats"]["sessions"], 1, "{}", read["stats"]);
    assert_eq!(read["stats"]["finished"], 1, "{}", read["stats"]);
    // A session of models says it has no scenario.
    let fresh = fresh_session(&app, &museum()).await;
    assert!(fresh["scenario"].is_null(), "{fresh}");
    assert!(fresh["prior_version"].is_null(), "{fresh}");
    assert!(
        fresh.as_object().unwrap().contains_key("scenario"),
        "{fresh}"
    );
    assert!(
        fresh.as_object().unwrap().contains_key("prior_version"),
        "{fresh}"
    );
}

async fn sessions_of_a_computing_scenario_follow_it(store: Store) {
    let app = spawn_app(store).await;
    let id = create_scenario(&app, &museum()).await;
    let response = post(&app, "/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(response.status, StatusCode::ACCEPTED, "{}", response.text);
    let session_id = id_of(response.json());
    assert_eq!(response.json()["status"], "queued", "{}", response.text);
    assert_eq!(response.json()["scenario"], json!(id));
    assert_eq!(session(&app, &session_id).await["status"], "queued");
    let query = get(&app, &format!("/v1/sessions/{session_id}/query")).await;
    assert_eq!(query.status, StatusCode::ACCEPTED, "{}", query.text);
    // Held until the scenario is computed.
    let waiting = async { get(&app, &format!("/v1/sessions/{session_id}?wait=5")).await };
    let computing = app.compute_after(Duration::from_millis(200));
    let (held, ()) = tokio::join!(waiting, computing);
    assert_eq!(held.status, StatusCode::OK, "{}", held.text);
    assert_eq!(held.json()["status"], "awaiting_answer", "{}", held.text);
    assert_eq!(held.json()["prior_version"], 0);
    let read = scenario(&app, &id).await;
    assert_eq!(held.json()["candidates"], read["candidates"]);
    // And it asks what a session started now asks.
    let later = start(&app, &id).await;
    assert_same_session(held.json(), &later, "started while computing");
}

async fn sessions_name_a_scenario_or_models_not_both(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let mut both = museum();
    both["scenario"] = json!(id);
    let response = post(&app, "/v1/sessions", &both).await;
    assert_eq!(
        response.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        response.text
    );
    assert!(response
        .content_type
        .starts_with("application/problem+json"));
    assert_eq!(
        response.json()["errors"][0]["pointer"],
        "/scenario",
        "{}",
        response.text
    );
    let unknown = post(
        &app,
        "/v1/sessions",
        &json!({"scenario": "0123456789abcdef0123456789abcdef"}),
    )
    .await;
    assert_eq!(unknown.status, StatusCode::NOT_FOUND, "{}", unknown.text);
    assert!(unknown.content_type.starts_with("application/problem+json"));
    let pointers: Vec<&Value> = unknown.json()["errors"]
        .as_array()
        .unwrap_or_else(|| panic!("no errors: {}", unknown.text))
        .iter()
        .map(|e| &e["pointer"])
        .collect();
    assert_eq!(pointers, vec![&json!("/scenario")], "{}", unknown.text);
    // A fresh session's id is no scenario either.
    let fresh = fresh_session(&app, &museum()).await;
    let not_a_scenario = post(&app, "/v1/sessions", &json!({"scenario": id_of(&fresh)})).await;
    assert_eq!(
        not_a_scenario.status,
        StatusCode::NOT_FOUND,
        "{}",
        not_a_scenario.text
    );
}

async fn a_failed_scenario_refuses_new_sessions(store: Store) {
    let mut settings = Settings::default();
    settings.budget.product_states = 2;
    settings.budget.chain_states = 2;
    let app = spawn_app_with(store, settings, false).await;
    let id = create_scenario(&app, &museum()).await;
    compute(&app).await;
    let read = scenario(&app, &id).await;
    assert_eq!(read["status"], "failed", "{read}");
    let failure = read["failure"].as_str().unwrap().to_owned();
    assert!(!failure.is_empty());
    let refused = post(&app, "/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(refused.status, StatusCode::CONFLICT, "{}", refused.text);
    assert!(refused.content_type.starts_with("application/problem+json"));
    let detail = refused.json()["detail"].as_str().unwrap_or("");
    assert!(
        detail.contains(&failure),
        "the detail {detail:?} does not give the failure {failure:?}"
    );
}

async fn a_scenario_s_sessions_ask_what_fresh_sessions_ask(store: Store) {
    let app = spawn_app(store).await;
    let seeded_1 = seeded(1);
    let seeded_2 = seeded(2);
    let seeded_3 = seeded(3);
    let patterns: [(&str, Answering); 6] = [
        ("all yes", &(all_yes as Pattern)),
        ("all no", &(all_no as Pattern)),
        ("alternating", &(alternating as Pattern)),
        ("seeded 1", &seeded_1),
        ("seeded 2", &seeded_2),
        ("seeded 3", &seeded_3),
    ];
    // Every difference, so that one field that differs does not hide
    // whether the others agree.
    let mut differences = Vec::new();
    for (example, body) in [("museum", museum()), ("grid", grid())] {
        let (id, _) = computed_scenario(&app, &body).await;
        for (name, pattern) in patterns {
            let context = format!("{example}, {name}");
            let of_scenario = start(&app, &id).await;
            let fresh = fresh_session(&app, &body).await;
            note_differences(
                &of_scenario,
                &fresh,
                &format!("{context}, created"),
                &mut differences,
            );
            let (a, b) = (id_of(&of_scenario), id_of(&fresh));
            let mut asked = 0;
            loop {
                let (now_a, now_b) = (session(&app, &a).await, session(&app, &b).await);
                let at = format!("{context}, after {asked} answers");
                note_differences(&now_a, &now_b, &at, &mut differences);
                assert_eq!(now_a["status"], now_b["status"], "{at}");
                assert_eq!(now_a["next_query"], now_b["next_query"], "{at}");
                if now_a["status"] == "finished" {
                    break;
                }
                let query_a = get(&app, &format!("/v1/sessions/{a}/query")).await;
                let query_b = get(&app, &format!("/v1/sessions/{b}/query")).await;
                assert_eq!(query_a.status, StatusCode::OK, "{}", query_a.text);
                assert_eq!(query_a.json(), query_b.json(), "{at}: the queries differ");
                let state = now_a["next_query"]["state"].as_str().unwrap().to_owned();
                let yes = pattern(asked, &state);
                let after_a = answer(&app, &a, &state, yes).await;
                let after_b = answer(&app, &b, &state, yes).await;
                let at = format!("{context}, answering {state}={yes}");
                note_differences(&after_a, &after_b, &at, &mut differences);
                asked += 1;
                assert!(asked < 100, "{context}: no end");
            }
            let policy_a = get(&app, &format!("/v1/sessions/{a}/policy")).await;
            let policy_b = get(&app, &format!("/v1/sessions/{b}/policy")).await;
            assert_eq!(policy_a.status, StatusCode::OK, "{}", policy_a.text);
            assert_eq!(
                policy_a.json(),
                policy_b.json(),
                "{context}: the policies differ"
            );
            assert!(asked > 0, "{context}: nothing was asked");
        }
    }
    let fields: BTreeSet<&str> = differences
        .iter()
        .filter_map(|d| d.split('`').nth(1))
        .collect();
    assert!(
        differences.is_empty(),
        "{} differences, in {fields:?}; the first of each:\n{}",
        differences.len(),
        fields
            .iter()
            .filter_map(|f| differences.iter().find(|d| d.contains(&format!("`{f}`"))))
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

async fn the_study_data_pages_through_every_finished_session_once(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let unfinished = start(&app, &id).await;
    let mut finished = Vec::new();
    let patterns: [Pattern; 5] = [all_yes, all_no, alternating, all_no, all_yes];
    for pattern in patterns {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &pattern).await;
        finished.push(id_of(&started));
    }
    // One question answered: not finished, not in the study data.
    let first = unfinished["next_query"]["state"]
        .as_str()
        .unwrap()
        .to_owned();
    answer(&app, &id_of(&unfinished), &first, true).await;
    assert_ne!(
        session(&app, &id_of(&unfinished)).await["status"],
        "finished"
    );

    let whole = study(&app, &id, 1000).await;
    let ids: Vec<String> = whole.iter().map(id_of).collect();
    assert_eq!(ids, finished, "oldest first, finished only");
    for limit in [1, 2, 3, 5] {
        let paged = study(&app, &id, limit).await;
        assert_eq!(paged, whole, "pages of {limit}");
    }
    // A session finished between two pages comes on a later one.
    let page = get(&app, &format!("/v1/scenarios/{id}/sessions?limit=2")).await;
    let first_page: Vec<Value> = page
        .text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(first_page, whole[..2].to_vec());
    let next = page.headers["link"].to_str().unwrap().to_owned();
    let late = start(&app, &id).await;
    drive(&app, &id_of(&late), &all_yes).await;
    finished.push(id_of(&late));
    let mut path = next[1..next.find('>').unwrap()].to_owned();
    let mut rest = Vec::new();
    loop {
        let page = get(&app, &path).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.text);
        rest.extend(
            page.text
                .lines()
                .map(|l| id_of(&serde_json::from_str(l).unwrap())),
        );
        match page.headers.get("link") {
            Some(link) => {
                let link = link.to_str().unwrap();
                path = link[1..link.find('>').unwrap()].to_owned();
            }
            None => break,
        }
    }
    assert_eq!(rest, finished[2..].to_vec(), "the pages after the first");
    let whole = study(&app, &id, 1000).await;

    // A full last page has a next, which is empty.
    let page = get(&app, &format!("/v1/scenarios/{id}/sessions?limit=6")).await;
    assert_eq!(page.status, StatusCode::OK);
    assert_eq!(page.text.lines().count(), 6);
    let link = page.headers.get("link").expect("a full page has a next");
    let next = link.to_str().unwrap();
    let target = &next[1..next.find('>').unwrap()];
    let rest = get(&app, target).await;
    assert_eq!(rest.status, StatusCode::OK, "{}", rest.text);
    assert!(rest.text.trim().is_empty(), "{}", rest.text);
    assert!(rest.headers.get("link").is_none());

    // Each row as the session says.
    for row in &whole {
        let id = id_of(row);
        let body = session(&app, &id).await;
        assert_eq!(row["created_at"], body["created_at"], "{row}");
        assert!(row["finished_at"].is_string(), "{row}");
        assert_eq!(row["prior_version"], 0, "{row}");
        let answers: Vec<Value> = row["answers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| json!({"state": a["state"], "is_subgoal": a["is_subgoal"]}))
            .collect();
        assert_eq!(json!(answers), body["answers"], "{row}");
        for a in row["answers"].as_array().unwrap() {
            let at = a["answered_at"].as_str().expect("answered_at");
            time::OffsetDateTime::parse(at, &time::format_description::well_known::Rfc3339)
                .unwrap_or_else(|e| panic!("{at}: {e}"));
        }
        // Every answer here was asked.
        assert_eq!(row["questions"], answers.len(), "{row}");
        let outcome = &body["outcome"];
        assert_eq!(row["outcome_kind"], outcome["kind"], "{row}");
        let subgoals = if outcome["kind"] == "achievable" {
            outcome["subgoals"].clone()
        } else {
            outcome["best_effort"]["subgoals"].clone()
        };
        let as_set = |v: &Value| -> BTreeSet<String> {
            v.as_array()
                .map(|a| a.iter().map(|s| s.as_str().unwrap().to_owned()).collect())
                .unwrap_or_default()
        };
        assert_eq!(
            as_set(&row["subgoals"]),
            as_set(&subgoals),
            "{row} vs {outcome}"
        );
    }
    // Finished times do not go backwards.
    let times: Vec<&str> = whole
        .iter()
        .map(|r| r["finished_at"].as_str().unwrap())
        .collect();
    let mut sorted = times.clone();
    sorted.sort();
    assert_eq!(times, sorted);

    // Bad page sizes.
    for bad in ["0", "1001", "-1", "two"] {
        let response = get(&app, &format!("/v1/scenarios/{id}/sessions?limit={bad}")).await;
        assert_eq!(
            response.status,
            StatusCode::BAD_REQUEST,
            "limit={bad}: {}",
            response.text
        );
        assert!(response
            .content_type
            .starts_with("application/problem+json"));
    }
    let most = get(&app, &format!("/v1/scenarios/{id}/sessions?limit=1000")).await;
    assert_eq!(most.status, StatusCode::OK);
    let unknown = get(
        &app,
        "/v1/scenarios/0123456789abcdef0123456789abcdef/sessions",
    )
    .await;
    assert_eq!(unknown.status, StatusCode::NOT_FOUND, "{}", unknown.text);
}

async fn the_study_data_as_csv(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let mut finished = Vec::new();
    for pattern in [all_yes as Pattern, all_no, alternating] {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &pattern).await;
        finished.push(id_of(&started));
    }
    let response = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions"),
        &[("accept", "text/csv")],
        None,
    )
    .await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    assert!(
        response.content_type.starts_with("text/csv"),
        "{}",
        response.content_type
    );
    let mut reader = csv::Reader::from_reader(response.body.as_slice());
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(
        header,
        [
            "id",
            "created_at",
            "finished_at",
            "prior_version",
            "answers",
            "questions",
            "outcome_kind",
            "subgoals",
            "participant",
            "attributes",
            "condition",
            "status",
            "consented_at",
            "completion_code",
        ]
    );
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let ids: Vec<&str> = records.iter().map(|r| &r[0]).collect();
    assert_eq!(ids, finished);
    let rows = study(&app, &id, 1000).await;
    for (record, row) in records.iter().zip(&rows) {
        assert_eq!(&record[1], row["created_at"].as_str().unwrap());
        assert_eq!(&record[2], row["finished_at"].as_str().unwrap());
        assert_eq!(&record[3], "0");
        assert_eq!(&record[5], row["questions"].to_string());
        assert_eq!(&record[6], row["outcome_kind"].as_str().unwrap());
        for a in row["answers"].as_array().unwrap() {
            assert!(
                record[4].contains(a["state"].as_str().unwrap()),
                "{record:?}"
            );
        }
        for s in row["subgoals"].as_array().unwrap() {
            assert!(record[7].contains(s.as_str().unwrap()), "{record:?}");
        }
    }
    // Paged in CSV too.
    let page = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions?limit=2"),
        &[("accept", "text/csv")],
        None,
    )
    .await;
    assert!(page.content_type.starts_with("text/csv"));
    let mut reader = csv::Reader::from_reader(page.body.as_slice());
    assert_eq!(reader.records().count(), 2);
    assert!(page.headers.get("link").is_some());
}

async fn volunteered_answers_are_not_questions(store: Store) {
    let app = spawn_app(store).await;
    let (id, read) = computed_scenario(&app, &museum()).await;
    let candidates = candidate_ids(&read);
    let started = start(&app, &id).await;
    let sid = id_of(&started);
    let asked_first = started["next_query"]["state"].as_str().unwrap().to_owned();
    // Volunteer a yes for a candidate that is not the one asked.
    let volunteered = candidates
        .iter()
        .find(|c| **c != asked_first && c.as_str() != "street")
        .unwrap()
        .clone();
    answer(&app, &sid, &volunteered, true).await;
    let mut sent = Sent {
        answers: vec![(volunteered.clone(), true, false)],
    };
    let rest = drive(&app, &sid, &all_no).await;
    sent.answers.extend(rest.answers);
    assert_eq!(session(&app, &sid).await["status"], "finished");
    let rows = study(&app, &id, 1000).await;
    assert_eq!(rows.len(), 1);
    let row = &rows[0];
    let asked = sent.answers.iter().filter(|a| a.2).count();
    assert_eq!(
        row["questions"], asked,
        "volunteered answers are not questions: {row}"
    );
    assert_eq!(row["answers"].as_array().unwrap().len(), sent.answers.len());
    assert_eq!(row["answers"][0]["state"], json!(volunteered));
    let stats = scenario(&app, &id).await["stats"].clone();
    let tally = stats["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["state"] == json!(volunteered))
        .unwrap()
        .clone();
    let asked_it = sent
        .answers
        .iter()
        .filter(|a| a.0 == volunteered && a.2)
        .count();
    assert_eq!(
        tally,
        json!({"state": volunteered, "asked": asked_it, "confirmed": 1, "denied": 0}),
        "{stats}"
    );
    assert_eq!(
        stats["questions"]["mean"].as_f64(),
        Some(asked as f64),
        "{stats}"
    );
}

/// What the stats should be, recounted from study rows and what was sent.
fn recount(rows: &[Value], candidates: &[String], sent: &HashMap<String, Sent>) -> Value {
    let questions: Vec<f64> = rows
        .iter()
        .map(|r| sent[&id_of(r)].answers.iter().filter(|a| a.2).count() as f64)
        .collect();
    let n = questions.len() as f64;
    let mean = questions.iter().sum::<f64>() / n;
    let sd = (questions.iter().map(|q| (q - mean).powi(2)).sum::<f64>() / n).sqrt();
    let mut counts = BTreeMap::<String, i64>::new();
    for q in &questions {
        *counts.entry(format!("{}", *q as usize)).or_default() += 1;
    }
    let tallies: Vec<Value> = candidates
        .iter()
        .map(|c| {
            let answers = || {
                rows.iter()
                    .flat_map(|r| sent[&id_of(r)].answers.iter())
                    .filter(|a| &a.0 == c)
            };
            json!({
                "state": c,
                "asked": answers().filter(|a| a.2).count(),
                "confirmed": answers().filter(|a| a.1).count(),
                "denied": answers().filter(|a| !a.1).count(),
            })
        })
        .collect();
    let kind = |k: &str| rows.iter().filter(|r| r["outcome_kind"] == k).count();
    json!({
        "mean": mean,
        "sd": sd,
        "counts": counts,
        "candidates": tallies,
        "outcomes": {"achievable": kind("achievable"), "infeasible": kind("infeasible")},
    })
}

async fn the_stats_are_a_recount_of_the_study_data(store: Store) {
    let app = spawn_app(store).await;
    for body in [museum(), grid()] {
        let (id, read) = computed_scenario(&app, &body).await;
        let candidates = candidate_ids(&read);
        let mut sent = HashMap::new();
        let seeds: Vec<_> = (10..16).map(seeded).collect();
        for (i, pattern) in seeds.iter().enumerate() {
            let started = start(&app, &id).await;
            let sid = id_of(&started);
            let mut these = Sent::default();
            if i % 3 == 1 {
                // Volunteer a no first, for the last candidate unless asked.
                let asked = started["next_query"]["state"].as_str().unwrap();
                let last = candidates.last().unwrap();
                if last != asked {
                    answer(&app, &sid, last, false).await;
                    these.answers.push((last.clone(), false, false));
                }
            }
            these
                .answers
                .extend(drive(&app, &sid, pattern).await.answers);
            sent.insert(sid, these);
        }
        for pattern in [all_yes as Pattern, all_no] {
            let started = start(&app, &id).await;
            let sid = id_of(&started);
            sent.insert(sid.clone(), drive(&app, &sid, &pattern).await);
        }
        // Started and answered once, unfinished: counted as a session only
        // (if one answer finished it, it is study data, and one more is
        // started and left unanswered).
        let open = start(&app, &id).await;
        let first = open["next_query"]["state"].as_str().unwrap().to_owned();
        answer(&app, &id_of(&open), &first, true).await;
        if session(&app, &id_of(&open)).await["status"] == "finished" {
            let answers = vec![(first, true, true)];
            sent.insert(id_of(&open), Sent { answers });
            start(&app, &id).await;
        }

        let volunteered = sent
            .values()
            .flat_map(|s| &s.answers)
            .filter(|a| !a.2)
            .count();
        assert!(volunteered > 0, "no volunteered answer was sent");
        let rows = study(&app, &id, 1000).await;
        assert_eq!(rows.len(), sent.len());
        for row in &rows {
            let mine = &sent[&id_of(row)];
            assert_eq!(
                row["questions"],
                mine.answers.iter().filter(|a| a.2).count(),
                "{row}"
            );
        }
        let stats = scenario(&app, &id).await["stats"].clone();
        assert_eq!(stats["sessions"], sent.len() + 1, "{stats}");
        assert_eq!(stats["finished"], sent.len(), "{stats}");
        let expected = recount(&rows, &candidates, &sent);
        let close = |a: &Value, b: &Value| (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-9;
        assert!(
            close(&stats["questions"]["mean"], &expected["mean"]),
            "{stats} vs {expected}"
        );
        assert!(
            close(&stats["questions"]["sd"], &expected["sd"]),
            "{stats} vs {expected}"
        );
        assert_eq!(stats["questions"]["counts"], expected["counts"], "{stats}");
        assert_eq!(stats["candidates"], expected["candidates"], "{stats}");
        assert_eq!(stats["outcomes"], expected["outcomes"], "{stats}");
    }
}

async fn a_learning_scenario_fits_a_new_prior_version(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(2);
    let (id, read) = computed_scenario(&app, &body).await;
    assert_eq!(read["learn"], true);
    let candidates = candidate_ids(&read);
    assert_declared_prior(&read["prior"], &candidates, &HashMap::new());
    let before = start(&app, &id).await;
    for pattern in [all_yes as Pattern, all_no] {
        let started = start(&app, &id).await;
        assert_eq!(started["prior_version"], 0);
        drive(&app, &id_of(&started), &pattern).await;
    }
    let prior = prior_reaching(&app, &id, 1).await;
    assert_eq!(
        prior["version"], 1,
        "no version 1 after two finished sessions: {prior}"
    );
    assert_eq!(prior["sessions_used"], 2, "{prior}");
    let classes = prior["classes"].as_array().unwrap();
    assert!(!classes.is_empty(), "{prior}");
    let weights: f64 = classes.iter().map(|c| c["weight"].as_f64().unwrap()).sum();
    assert!(
        (weights - 1.0).abs() < 1e-9,
        "weights sum to {weights}: {prior}"
    );
    for class in classes {
        let p = class["p"].as_object().unwrap();
        let keys: BTreeSet<&str> = p.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            candidates
                .iter()
                .map(String::as_str)
                .collect::<BTreeSet<&str>>(),
            "{prior}"
        );
        for (state, value) in p {
            let value = value.as_f64().unwrap();
            assert!(value > 0.0 && value < 1.0, "p[{state}] = {value}");
        }
    }
    assert!(prior["log_likelihood"].as_f64().is_some(), "{prior}");
    assert!(prior["bic"].as_f64().is_some(), "{prior}");
    // The scenario shows its current version.
    assert_eq!(scenario(&app, &id).await["prior"], prior);
    // Sessions from now on are asked under it; the one before keeps its own.
    let after = start(&app, &id).await;
    assert_eq!(after["prior_version"], 1, "{after}");
    assert_eq!(session(&app, &id_of(&before)).await["prior_version"], 0);
    drive(&app, &id_of(&before), &all_yes).await;
    assert_eq!(session(&app, &id_of(&before)).await["prior_version"], 0);
    let rows = study(&app, &id, 1000).await;
    let row = rows.iter().find(|r| r["id"] == before["id"]).unwrap();
    assert_eq!(row["prior_version"], 0, "{row}");
    // Versions by number.
    let declared = get(&app, &format!("/v1/scenarios/{id}/prior?version=0")).await;
    assert_eq!(declared.status, StatusCode::OK, "{}", declared.text);
    assert_declared_prior(declared.json(), &candidates, &HashMap::new());
    let one = get(&app, &format!("/v1/scenarios/{id}/prior?version=1")).await;
    assert_eq!(one.status, StatusCode::OK, "{}", one.text);
    assert_eq!(one.json(), &prior);
    let missing = get(&app, &format!("/v1/scenarios/{id}/prior?version=99")).await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND, "{}", missing.text);
    assert!(missing.content_type.starts_with("application/problem+json"));
    let unknown = get(&app, "/v1/scenarios/0123456789abcdef0123456789abcdef/prior").await;
    assert_eq!(unknown.status, StatusCode::NOT_FOUND, "{}", unknown.text);

    // A declared prior other than one half shows in version 0.
    let mut body = museum();
    body["learn"] = json!(true);
    body["options"] = json!({"priors": {"bridge": 0.8, "centre": 0.3}});
    let (other, read) = computed_scenario(&app, &body).await;
    let declared = HashMap::from([("bridge", 0.8), ("centre", 0.3)]);
    assert_declared_prior(&read["prior"], &candidate_ids(&read), &declared);
    let version_0 = get(&app, &format!("/v1/scenarios/{other}/prior?version=0")).await;
    assert_declared_prior(version_0.json(), &candidate_ids(&read), &declared);
}

async fn without_learning_the_prior_stays_declared(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["refit_every"] = json!(1);
    let (id, read) = computed_scenario(&app, &body).await;
    assert_eq!(read["learn"], false);
    let patterns = [
        all_yes as Pattern,
        all_no,
        alternating,
        all_yes,
        all_no,
        alternating,
    ];
    for pattern in patterns {
        let started = start(&app, &id).await;
        drive(&app, &id_of(&started), &pattern).await;
    }
    // Give a background fit, if one were (wrongly) started, time to land.
    let mut prior = Value::Null;
    for _ in 0..25 {
        prior = get(&app, &format!("/v1/scenarios/{id}/prior"))
            .await
            .json()
            .clone();
        assert_eq!(
            prior["version"], 0,
            "a scenario that does not learn fitted {prior}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_declared_prior(&prior, &candidate_ids(&read), &HashMap::new());
    assert_eq!(
        get(&app, &format!("/v1/scenarios/{id}/prior?version=1"))
            .await
            .status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(start(&app, &id).await["prior_version"], 0);
    assert_eq!(scenario(&app, &id).await["stats"]["finished"], 6);
}

async fn deleting_a_session_removes_it_from_the_study(store: Store) {
    let app = spawn_app(store).await;
    let (id, read) = computed_scenario(&app, &museum()).await;
    let candidates = candidate_ids(&read);
    let mut sent = HashMap::new();
    let mut order = Vec::new();
    for pattern in [all_yes as Pattern, all_no, alternating, all_no] {
        let started = start(&app, &id).await;
        let sid = id_of(&started);
        sent.insert(sid.clone(), drive(&app, &sid, &pattern).await);
        order.push(sid);
    }
    let gone = order.remove(1);
    let response = delete(&app, &format!("/v1/sessions/{gone}")).await;
    assert_eq!(response.status, StatusCode::NO_CONTENT, "{}", response.text);
    sent.remove(&gone);
    let rows = study(&app, &id, 1000).await;
    let ids: Vec<String> = rows.iter().map(id_of).collect();
    assert_eq!(ids, order);
    let stats = scenario(&app, &id).await["stats"].clone();
    assert_eq!(stats["sessions"], 3, "{stats}");
    assert_eq!(stats["finished"], 3, "{stats}");
    let expected = recount(&rows, &candidates, &sent);
    assert_eq!(stats["candidates"], expected["candidates"], "{stats}");
    assert_eq!(stats["outcomes"], expected["outcomes"], "{stats}");
    assert_eq!(stats["questions"]["counts"], expected["counts"], "{stats}");

    // A learning scenario does not fit on a deleted session.
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(2);
    let (learning, _) = computed_scenario(&app, &body).await;
    let first = start(&app, &learning).await;
    drive(&app, &id_of(&first), &all_yes).await;
    assert_eq!(
        delete(&app, &format!("/v1/sessions/{}", id_of(&first)))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    let second = start(&app, &learning).await;
    drive(&app, &id_of(&second), &all_no).await;
    for _ in 0..25 {
        let prior = get(&app, &format!("/v1/scenarios/{learning}/prior"))
            .await
            .json()
            .clone();
        assert_eq!(
            prior["version"], 0,
            "fitted with a deleted session: {prior}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let third = start(&app, &learning).await;
    drive(&app, &id_of(&third), &alternating).await;
    let prior = prior_reaching(&app, &learning, 1).await;
    assert_eq!(prior["version"], 1, "{prior}");
    assert_eq!(prior["sessions_used"], 2, "{prior}");
}

async fn deleting_a_scenario_deletes_its_sessions(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let open = start(&app, &id).await;
    let done = start(&app, &id).await;
    drive(&app, &id_of(&done), &all_yes).await;
    let fresh = fresh_session(&app, &museum()).await;
    let response = delete(&app, &format!("/v1/scenarios/{id}")).await;
    assert_eq!(response.status, StatusCode::NO_CONTENT, "{}", response.text);
    assert!(response.body.is_empty());
    for path in [
        format!("/v1/scenarios/{id}"),
        format!("/v1/scenarios/{id}/sessions"),
        format!("/v1/scenarios/{id}/prior"),
        format!("/v1/sessions/{}", id_of(&open)),
        format!("/v1/sessions/{}", id_of(&done)),
        format!("/v1/sessions/{}/query", id_of(&open)),
    ] {
        let response = get(&app, &path).await;
        assert_eq!(
            response.status,
            StatusCode::NOT_FOUND,
            "{path}: {}",
            response.text
        );
        assert!(
            response
                .content_type
                .starts_with("application/problem+json"),
            "{path}"
        );
    }
    assert_eq!(
        delete(&app, &format!("/v1/scenarios/{id}")).await.status,
        StatusCode::NOT_FOUND
    );
    let new = post(&app, "/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(new.status, StatusCode::NOT_FOUND, "{}", new.text);
    // Other sessions stay.
    assert_eq!(
        session(&app, &id_of(&fresh)).await["status"],
        "awaiting_answer"
    );
    assert_eq!(app.count_rows("sessions").await, 1);
    // A scenario is not deleted as a session.
    let (other, _) = computed_scenario(&app, &museum()).await;
    assert_eq!(
        delete(&app, &format!("/v1/sessions/{other}")).await.status,
        StatusCode::NOT_FOUND
    );
    scenario(&app, &other).await;
}

/// Study data outlives `--session-ttl`: a scenario and its sessions,
/// finished or not, never expire with it. A scenario expires only at the
/// `expires_at` it sets, and its sessions go with it.
async fn a_scenario_expires_only_when_it_says(store: Store) {
    let settings = Settings {
        session_ttl: Some(Duration::from_millis(1000)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let (kept, read) = computed_scenario(&app, &museum()).await;
    assert!(read["expires_at"].is_null(), "{read}");
    let mut finished = start(&app, &kept).await;
    assert!(finished["expires_at"].is_null(), "{finished}");
    while finished["status"] == "awaiting_answer" {
        let state = next_state(&finished);
        finished = answer(&app, &id_of(&finished), &state, true).await;
    }
    assert!(finished["expires_at"].is_null(), "{finished}");
    let unfinished = start(&app, &kept).await;
    let own = app.create(&museum()).await;
    let at = time::OffsetDateTime::now_utc() + time::Duration::milliseconds(1500);
    let mut expiring = museum();
    expiring["expires_at"] = json!(at
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap());
    let (id, read) = computed_scenario(&app, &expiring).await;
    let expires = time::OffsetDateTime::parse(
        read["expires_at"].as_str().expect("an expiry"),
        &time::format_description::well_known::Rfc3339,
    )
    .unwrap();
    assert!(
        (expires - at).abs() < time::Duration::milliseconds(1),
        "{read}"
    );
    let doomed = start(&app, &id).await;
    tokio::time::sleep(Duration::from_millis(2200)).await;
    app.state.store.evict_expired().await.unwrap();
    let gone = get(&app, &format!("/v1/scenarios/{id}")).await;
    assert_eq!(gone.status, StatusCode::NOT_FOUND, "{}", gone.text);
    let new = post(&app, "/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(new.status, StatusCode::NOT_FOUND, "{}", new.text);
    let doomed = get(&app, &format!("/v1/sessions/{}", id_of(&doomed))).await;
    assert_eq!(doomed.status, StatusCode::NOT_FOUND, "{}", doomed.text);
    // Past the session lifetime, the plain session is gone and the study's stay.
    let own = get(&app, &format!("/v1/sessions/{own}")).await;
    assert_eq!(own.status, StatusCode::NOT_FOUND, "{}", own.text);
    assert_eq!(scenario(&app, &kept).await["stats"]["finished"], 1);
    for session in [&finished, &unfinished] {
        let read = get(&app, &format!("/v1/sessions/{}", id_of(session))).await;
        assert_eq!(read.status, StatusCode::OK, "{}", read.text);
    }
}

/// Models with `n` candidates the robot cannot honour: every session asks
/// about each of them in turn, and "no" keeps it open until the last.
fn one_question_each(n: usize) -> Value {
    let mut states = vec![json!("start"), json!("goal")];
    let mut robot = vec![json!({"from": "start", "action": "go", "outcomes": {"goal": 1.0}})];
    let mut humans = Vec::new();
    for i in 0..n {
        let c = format!("c{i}");
        states.push(json!(c));
        robot.push(json!({"from": c, "action": "go", "outcomes": {"goal": 1.0}}));
        humans.push(json!({"transitions": [
            {"from": "start", "action": "go", "outcomes": {c.clone(): 1.0}},
            {"from": c, "action": "go", "outcomes": {"goal": 1.0}},
        ]}));
    }
    json!({
        "robot": {"states": states, "start": "start", "goals": ["goal"], "transitions": robot},
        "humans": humans,
    })
}

/// The next question of a session's body.
fn next_state(body: &Value) -> String {
    body["next_query"]["state"]
        .as_str()
        .unwrap_or_else(|| panic!("no next question: {body}"))
        .to_owned()
}

/// A session answered again after its scenario or itself was deleted, or
/// after it expired, is a 404, however recently this process answered it;
/// while it lives, each answer's body is the stored session's.
async fn answers_after_a_deletion_or_expiry_are_refused(store: Store) {
    let settings = Settings {
        session_ttl: Some(Duration::from_millis(3000)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let models = one_question_each(4);
    let refused = |response: TestResponse, what: &str| {
        assert_eq!(
            response.status,
            StatusCode::NOT_FOUND,
            "{what}: {}",
            response.text
        );
        assert!(
            response
                .content_type
                .starts_with("application/problem+json"),
            "{what}"
        );
        let detail = response.json()["detail"].as_str().unwrap_or_default();
        assert!(detail.starts_with("no session"), "{what}: {detail}");
    };
    let answer_next = |body: Value| {
        let app = &app;
        async move {
            let (id, state) = (id_of(&body), next_state(&body));
            post(
                app,
                &format!("/v1/sessions/{id}/answers"),
                &json!({"state": state, "is_subgoal": false}),
            )
            .await
        }
    };

    // Each answer's body is what a read of the session gives.
    let (scenario_id, _) = computed_scenario(&app, &models).await;
    let mut body = start(&app, &scenario_id).await;
    for _ in 0..2 {
        let answered = answer_next(body).await;
        assert_eq!(answered.status, StatusCode::OK, "{}", answered.text);
        body = answered.json().clone();
        assert_eq!(body, session(&app, &id_of(&body)).await);
    }

    // Finished, it takes repeats and refuses new answers.
    let (finished_id, _) = computed_scenario(&app, &models).await;
    let mut done = start(&app, &finished_id).await;
    let mut last = String::new();
    while done["status"] == "awaiting_answer" {
        last = next_state(&done);
        done = answer(&app, &id_of(&done), &last, false).await;
    }
    let repeat = answer(&app, &id_of(&done), &last, false).await;
    assert_eq!(repeat, done);
    let other = post(
        &app,
        &format!("/v1/sessions/{}/answers", id_of(&done)),
        &json!({"state": last, "is_subgoal": true}),
    )
    .await;
    assert_eq!(other.status, StatusCode::CONFLICT, "{}", other.text);

    // Its scenario deleted.
    assert_eq!(
        delete(&app, &format!("/v1/scenarios/{scenario_id}"))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    refused(answer_next(body).await, "scenario deleted");

    // Itself deleted.
    let (scenario_id, _) = computed_scenario(&app, &models).await;
    let first = start(&app, &scenario_id).await;
    let answered = answer_next(first).await.json().clone();
    assert_eq!(
        delete(&app, &format!("/v1/sessions/{}", id_of(&answered)))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    refused(answer_next(answered).await, "session deleted");

    // Its scenario expired: at the time the scenario set, with its sessions.
    let mut expiring = models.clone();
    let at = time::OffsetDateTime::now_utc() + time::Duration::milliseconds(2500);
    expiring["expires_at"] = json!(at
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap());
    let (scenario_id, _) = computed_scenario(&app, &expiring).await;
    let first = start(&app, &scenario_id).await;
    let answered = answer_next(first).await.json().clone();
    tokio::time::sleep(Duration::from_millis(3000)).await;
    refused(answer_next(answered).await, "scenario expired");
}

async fn bad_scenario_requests_point_at_the_field(store: Store) {
    let app = spawn_app(store).await;
    let with = |field: &str, value: Value| {
        let mut body = museum();
        body[field] = value;
        body
    };
    let mut bad_human = museum();
    bad_human["humans"][0]["transitions"][1]["outcomes"] = json!({"bridge": 0.5});
    let cases = [
        (with("learn", json!("yes")), "/learn"),
        (with("refit_every", json!(0)), "/refit_every"),
        (with("refit_every", json!(10001)), "/refit_every"),
        (with("refit_every", json!(1.5)), "/refit_every"),
        (with("refit_every", json!(-3)), "/refit_every"),
        (with("refit_every", json!("10")), "/refit_every"),
        (with("prior_strength", json!(0)), "/prior_strength"),
        (with("prior_strength", json!(-1)), "/prior_strength"),
        (with("prior_strength", json!("2")), "/prior_strength"),
        (with("name", json!("")), "/name"),
        (with("options", json!({"discount": 2})), "/options/discount"),
        (bad_human, "/humans/0/transitions/1/outcomes"),
    ];
    for (body, pointer) in cases {
        let response = post(&app, "/v1/scenarios", &body).await;
        assert_eq!(
            response.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{pointer}: {}",
            response.text
        );
        assert!(
            response
                .content_type
                .starts_with("application/problem+json"),
            "{pointer}: {}",
            response.content_type
        );
        assert_eq!(
            response.json()["errors"][0]["pointer"],
            pointer,
            "{}",
            response.text
        );
    }
    // The bounds themselves are accepted.
    for (field, value) in [
        ("refit_every", json!(1)),
        ("refit_every", json!(10000)),
        ("prior_strength", json!(0.001)),
        ("learn", json!(false)),
    ] {
        let response = post(&app, "/v1/scenarios", &with(field, value.clone())).await;
        assert_eq!(
            response.status,
            StatusCode::ACCEPTED,
            "{field}={value}: {}",
            response.text
        );
    }
}

async fn idempotent_sessions_of_a_scenario(store: Store) {
    let app = spawn_app(store).await;
    let (id, _) = computed_scenario(&app, &museum()).await;
    let first = post_keyed(&app, "visitor-7", &json!({"scenario": id})).await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.text);
    let repeat = post_keyed(&app, "visitor-7", &json!({"scenario": id})).await;
    assert!(repeat.status.is_success(), "{}", repeat.text);
    assert_eq!(repeat.json()["id"], first.json()["id"], "{}", repeat.text);
    let other = post_keyed(&app, "visitor-8", &json!({"scenario": id})).await;
    assert_eq!(other.status, StatusCode::CREATED, "{}", other.text);
    assert_ne!(other.json()["id"], first.json()["id"]);
    let misused = post_keyed(&app, "visitor-7", &museum()).await;
    assert_eq!(
        misused.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        misused.text
    );
    assert_eq!(scenario(&app, &id).await["stats"]["sessions"], 2);
}

/// `POST /v1/sessions` with an `Idempotency-Key`.
async fn post_keyed(app: &TestApp, key: &str, body: &Value) -> TestResponse {
    call(
        app,
        Method::POST,
        "/v1/sessions",
        &[("idempotency-key", key)],
        Some(body),
    )
    .await
}

/// The scenario routes through the checking harness: every response must
/// be declared by `openapi.yaml` and fit its schema.
async fn scenario_responses_fit_the_openapi_document(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(1);
    let created = app.post("/v1/scenarios", &body).await;
    assert_eq!(created.status, StatusCode::ACCEPTED);
    let id = id_of(created.json());
    let queued_session = app.post("/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(queued_session.status, StatusCode::ACCEPTED);
    compute(&app).await;
    app.get(&format!("/v1/scenarios/{id}")).await;
    let started = app.post("/v1/sessions", &json!({"scenario": id})).await;
    assert_eq!(started.status, StatusCode::CREATED);
    let sid = id_of(started.json());
    app.get(&format!("/v1/sessions/{sid}")).await;
    let state = started.json()["next_query"]["state"]
        .as_str()
        .unwrap()
        .to_owned();
    app.answer(&sid, &state, true).await;
    drive(&app, &sid, &all_yes).await;
    prior_reaching(&app, &id, 1).await;
    app.get(&format!("/v1/scenarios/{id}/prior")).await;
    app.get(&format!("/v1/scenarios/{id}/prior?version=0"))
        .await;
    app.get(&format!("/v1/scenarios/{id}/prior?version=99"))
        .await;
    app.get(&format!("/v1/scenarios/{id}/sessions?limit=1"))
        .await;
    app.send_with(
        Method::GET,
        &format!("/v1/scenarios/{id}/sessions"),
        &[("accept", "text/csv")],
        Vec::new(),
    )
    .await;
    app.get(&format!("/v1/scenarios/{id}/sessions?limit=0"))
        .await;
    let mut bad = museum();
    bad["refit_every"] = json!(0);
    app.post("/v1/scenarios", &bad).await;
    app.post(
        "/v1/sessions",
        &json!({"scenario": "0123456789abcdef0123456789abcdef"}),
    )
    .await;
    app.get("/v1/scenarios/0123456789abcdef0123456789abcdef")
        .await;
    let fresh = app.post("/v1/sessions", &museum()).await;
    compute(&app).await;
    app.get(&format!("/v1/sessions/{}", id_of(fresh.json())))
        .await;
    app.delete(&format!("/v1/scenarios/{id}")).await;
}

/// Two processes on one PostgreSQL database: a scenario posted to one,
/// sessions of it started and answered on both in turn, each asking what
/// a fresh session asks; the learned prior one fits is the one the other
/// starts its next sessions with.
#[tokio::test]
async fn two_processes_share_a_scenario() {
    if !implicit_goals_testkit::postgres::available() {
        return;
    }
    let one = spawn_app(Store::Postgres).await;
    let two = crate::harness::reopen_app(Settings::default(), &one.database).await;
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(2);
    let (id, _) = computed_scenario(&one, &body).await;
    let fresh_body = museum();
    for (n, pattern) in [all_yes as Pattern, all_no].into_iter().enumerate() {
        let mut person = start(if n == 0 { &two } else { &one }, &id).await;
        assert_eq!(person["prior_version"], 0, "{person}");
        let mut fresh = fresh_session(&one, &fresh_body).await;
        let mut turn = 0;
        while person["status"] == "awaiting_answer" {
            assert_same_session(&person, &fresh, &format!("person {n}, turn {turn}"));
            let state = person["next_query"]["state"].as_str().unwrap().to_owned();
            let yes = pattern(turn, &state);
            let app = if turn % 2 == 0 { &one } else { &two };
            person = answer(app, &id_of(&person), &state, yes).await;
            fresh = answer(&one, &id_of(&fresh), &state, yes).await;
            turn += 1;
        }
        assert_same_session(&person, &fresh, &format!("person {n}, finished"));
        let other = session(if turn % 2 == 0 { &two } else { &one }, &id_of(&person)).await;
        assert_eq!(other, person, "both processes show the same session");
    }
    let fitted = prior_reaching(&one, &id, 1).await;
    assert_eq!(fitted["version"], 1, "{fitted}");
    assert_eq!(fitted["sessions_used"], 2, "{fitted}");
    let seen = get(&two, &format!("/v1/scenarios/{id}/prior?version=1")).await;
    assert_eq!(
        seen.json(),
        &fitted,
        "the other process reads the same version"
    );
    let next = start(&two, &id).await;
    assert_eq!(next["prior_version"], 1, "{next}");
}

/// A session answered through two processes in turn: each answer is
/// decided on the session as stored, although the other process answered
/// since this one last did; repeats and conflicts are seen across them.
#[tokio::test]
async fn answers_through_two_processes_in_turn() {
    if !implicit_goals_testkit::postgres::available() {
        return;
    }
    let one = spawn_app(Store::Postgres).await;
    let two = crate::harness::reopen_app(Settings::default(), &one.database).await;
    let (id, _) = computed_scenario(&one, &one_question_each(6)).await;
    let mut body = start(&one, &id).await;
    let mut sent = Vec::new();
    for turn in 0..4 {
        let app = if turn % 2 == 0 { &one } else { &two };
        let state = next_state(&body);
        body = answer(app, &id_of(&body), &state, false).await;
        sent.push(json!({"state": state, "is_subgoal": false}));
        assert_eq!(body["answers"], json!(sent), "turn {turn}: {body}");
    }
    let session_id = id_of(&body);
    // `one` answered last at turn 2; `two` answered since.
    let repeat = answer(&one, &session_id, sent[3]["state"].as_str().unwrap(), false).await;
    assert_eq!(repeat["answers"], json!(sent), "{repeat}");
    let conflict = post(
        &one,
        &format!("/v1/sessions/{session_id}/answers"),
        &json!({"state": sent[1]["state"], "is_subgoal": true}),
    )
    .await;
    assert_eq!(conflict.status, StatusCode::CONFLICT, "{}", conflict.text);
    let state = next_state(&body);
    body = answer(&one, &session_id, &state, false).await;
    sent.push(json!({"state": state, "is_subgoal": false}));
    assert_eq!(body["answers"], json!(sent), "{body}");
    assert_eq!(session(&two, &session_id).await, body);
    // Deleted through the other process.
    assert_eq!(
        delete(&two, &format!("/v1/sessions/{session_id}"))
            .await
            .status,
        StatusCode::NO_CONTENT
    );
    let state = next_state(&body);
    let gone = post(
        &one,
        &format!("/v1/sessions/{session_id}/answers"),
        &json!({"state": state, "is_subgoal": false}),
    )
    .await;
    assert_eq!(gone.status, StatusCode::NOT_FOUND, "{}", gone.text);
}
