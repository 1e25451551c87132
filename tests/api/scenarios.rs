//! Scenarios: one task computed once and asked of many people. A scenario
//! is read, waited on and tagged like a session; its sessions start
//! computed and ask exactly what a session of the same models asks, on one
//! process or two. The study data, the learned prior and what ends a
//! scenario have files of their own (`scenario_data`, `learning`,
//! `scenario_lifetime`).
//!
//! The behaviour is checked here through the router directly (`call`), so
//! that a gap in `openapi.yaml` cannot hide it; whether the scenario
//! routes' responses fit `openapi.yaml` is a test of its own
//! (`scenario_responses_fit_the_openapi_document`), through the checking
//! harness. One file: each test here is a scenario behaving as a session.

use std::collections::{BTreeSet, HashMap};
use std::time::Duration;

use axum::http::{Method, StatusCode};
use implicit_goals::runtime::worker::{run_once, RunOnce};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store, TestApp, TestResponse};

use crate::scenario_support::*;

on_both_stores!(
    a_scenario_is_computed_once_and_read_like_a_session,
    sessions_of_a_computed_scenario_start_computed,
    sessions_of_a_computing_scenario_follow_it,
    sessions_name_a_scenario_or_models_not_both,
    a_failed_scenario_refuses_new_sessions,
    a_scenario_s_sessions_ask_what_fresh_sessions_ask,
    bad_scenario_requests_point_at_the_field,
    idempotent_sessions_of_a_scenario,
    scenario_responses_fit_the_openapi_document,
);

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
