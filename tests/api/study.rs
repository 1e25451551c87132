//! Running a study: the scenario's rules of taking part (closing, its
//! number of sessions, joins a minute, abandonment), where a finished
//! session sends its participant, and the study data with its timing, its
//! statuses, participant ids as given, pseudonymised or left out, and a
//! row per answer.

use std::collections::BTreeSet;
use std::time::Duration;

use axum::http::{Method, StatusCode};
use implicit_goals::keys::pseudonym;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};

use crate::harness::{on_both_stores, spawn_app_with, Store, TestApp, TestResponse};

on_both_stores!(
    a_closed_or_full_scenario_refuses_joins_but_not_its_participants,
    a_join_refused_anyway_says_so_before_asking_for_consent,
    joins_past_the_rate_are_told_when_to_come_back,
    an_idle_session_is_abandoned_and_kept,
    a_finished_session_sends_its_participant_on,
    a_session_finished_when_it_starts_is_sent_on_at_once,
    a_participant_draws_the_task_only_when_the_scenario_shows_it,
    the_study_data_holds_every_participant_and_their_timing,
);

const TOKEN: &str = "operator";

async fn app(store: Store) -> TestApp {
    let settings = Settings {
        api_token: Some(TOKEN.into()),
        ..Settings::default()
    };
    spawn_app_with(store, settings, false).await
}

async fn call(
    app: &TestApp,
    method: Method,
    path: &str,
    key: &str,
    body: Option<&Value>,
    accept: Option<&str>,
) -> TestResponse {
    let authorization = format!("Bearer {key}");
    let mut headers = vec![
        ("content-type", "application/json"),
        ("authorization", authorization.as_str()),
    ];
    if let Some(accept) = accept {
        headers.push(("accept", accept));
    }
    let bytes = body.map_or_else(Vec::new, |b| serde_json::to_vec(b).unwrap());
    app.send_with(method, path, &headers, bytes).await
}

/// A computed museum scenario with `rules`; its id and join key.
async fn scenario(app: &TestApp, rules: Value) -> (String, String) {
    let mut body = museum();
    body.as_object_mut()
        .unwrap()
        .extend(rules.as_object().unwrap().clone());
    let created = call(app, Method::POST, "/v1/scenarios", TOKEN, Some(&body), None).await;
    assert_eq!(created.status, StatusCode::ACCEPTED, "{}", created.text);
    while let implicit_goals::runtime::worker::RunOnce::Computed(_) =
        implicit_goals::runtime::worker::run_once(&app.state)
            .await
            .unwrap()
    {}
    let id = created.json()["id"].as_str().unwrap().to_owned();
    let key = created.json()["join_key"].as_str().unwrap().to_owned();
    (id, key)
}

async fn join(app: &TestApp, scenario: &str, key: &str, extra: Value) -> TestResponse {
    let mut body = json!({"scenario": scenario});
    body.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    call(app, Method::POST, "/v1/sessions", key, Some(&body), None).await
}

/// Answers a joined session's questions with its own key (each after
/// `think` and reporting it as the response time) until it finishes; the
/// finished body.
async fn finish(app: &TestApp, joined: &Value, think: Duration) -> Value {
    let id = joined["id"].as_str().unwrap().to_owned();
    let key = joined["session_key"].as_str().unwrap().to_owned();
    let mut body = joined.clone();
    while body["status"] == "awaiting_answer" {
        tokio::time::sleep(think).await;
        let state = body["next_query"]["state"].clone();
        let answer = json!({"state": state, "is_subgoal": false,
                            "response_ms": think.as_millis() as u64});
        let path = format!("/v1/sessions/{id}/answers");
        let answered = call(app, Method::POST, &path, &key, Some(&answer), None).await;
        assert_eq!(answered.status, StatusCode::OK, "{}", answered.text);
        body = answered.json().clone();
    }
    body
}

fn kind(response: &TestResponse) -> &str {
    response.json()["type"].as_str().unwrap_or_default()
}

async fn a_closed_or_full_scenario_refuses_joins_but_not_its_participants(store: Store) {
    let app = app(store).await;
    let (full, key) = scenario(&app, json!({"max_sessions": 2})).await;
    let first = join(&app, &full, &key, json!({"participant": "p1"})).await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.text);
    assert_eq!(
        join(&app, &full, &key, json!({})).await.status,
        StatusCode::CREATED
    );
    let view = format!("/v1/scenarios/{full}/join");
    let seen = call(&app, Method::GET, &view, &key, None, None).await;
    assert_eq!(seen.json()["accepting"], json!(false), "{}", seen.text);
    let refused = join(&app, &full, &key, json!({"participant": "p3"})).await;
    assert_eq!(refused.status, StatusCode::CONFLICT, "{}", refused.text);
    assert_eq!(kind(&refused), "urn:implicit-goals:problem:scenario-full");
    let again = join(&app, &full, &key, json!({"participant": "p1"})).await;
    assert_eq!(
        again.status,
        StatusCode::OK,
        "a participant of a full scenario comes back"
    );

    let (closing, key) = scenario(&app, json!({})).await;
    let before = join(&app, &closing, &key, json!({"participant": "early"})).await;
    assert_eq!(before.status, StatusCode::CREATED);
    let path = format!("/v1/scenarios/{closing}/close");
    let closed = call(&app, Method::POST, &path, TOKEN, None, None).await;
    assert_eq!(closed.status, StatusCode::OK, "{}", closed.text);
    assert!(closed.json()["closed_at"].is_string(), "{}", closed.text);
    let late = join(&app, &closing, &key, json!({"participant": "late"})).await;
    assert_eq!(late.status, StatusCode::CONFLICT, "{}", late.text);
    assert_eq!(kind(&late), "urn:implicit-goals:problem:scenario-closed");
    let view = format!("/v1/scenarios/{closing}/join");
    let seen = call(&app, Method::GET, &view, &key, None, None).await;
    assert_eq!(seen.json()["accepting"], json!(false));
    let early = join(&app, &closing, &key, json!({"participant": "early"})).await;
    assert_eq!(early.status, StatusCode::OK);
    let answered = finish(&app, early.json(), Duration::ZERO).await;
    assert_eq!(
        answered["status"], "finished",
        "a closed scenario's sessions go on"
    );

    let past = time::OffsetDateTime::now_utc() - time::Duration::seconds(1);
    let past = past
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap();
    let (over, key) = scenario(&app, json!({"closes_at": past})).await;
    let late = join(&app, &over, &key, json!({})).await;
    assert_eq!(late.status, StatusCode::CONFLICT, "{}", late.text);
    assert_eq!(kind(&late), "urn:implicit-goals:problem:scenario-closed");
    let body = call(
        &app,
        Method::GET,
        &format!("/v1/scenarios/{over}"),
        TOKEN,
        None,
        None,
    )
    .await;
    let closed_at = body.json()["closed_at"]
        .as_str()
        .unwrap_or_default()
        .to_owned();
    assert_eq!(
        implicit_goals::participation::millis_of(&closed_at),
        implicit_goals::participation::millis_of(&past),
        "a passed closes_at is when it closed: {}",
        body.text
    );
}

async fn a_join_refused_anyway_says_so_before_asking_for_consent(store: Store) {
    let app = app(store).await;
    let consent = json!({"consent": "I agree.", "max_sessions": 1});
    let (full, key) = scenario(&app, consent.clone()).await;
    let first = join(&app, &full, &key, json!({"consent": true})).await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.text);
    let late = join(&app, &full, &key, json!({"participant": "late"})).await;
    assert_eq!(late.status, StatusCode::CONFLICT, "{}", late.text);
    assert_eq!(kind(&late), "urn:implicit-goals:problem:scenario-full");

    let (closing, key) = scenario(&app, consent).await;
    let path = format!("/v1/scenarios/{closing}/close");
    call(&app, Method::POST, &path, TOKEN, None, None).await;
    let late = join(&app, &closing, &key, json!({"participant": "late"})).await;
    assert_eq!(late.status, StatusCode::CONFLICT, "{}", late.text);
    assert_eq!(kind(&late), "urn:implicit-goals:problem:scenario-closed");

    let (open, key) = scenario(&app, json!({"consent": "I agree."})).await;
    let unconsented = join(&app, &open, &key, json!({"participant": "p"})).await;
    assert_eq!(unconsented.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(unconsented.json()["errors"][0]["pointer"], "/consent");
}

async fn joins_past_the_rate_are_told_when_to_come_back(store: Store) {
    let app = app(store).await;
    let (id, key) = scenario(&app, json!({"joins_per_minute": 3})).await;
    for _ in 0..3 {
        assert_eq!(
            join(&app, &id, &key, json!({})).await.status,
            StatusCode::CREATED
        );
    }
    let refused = join(&app, &id, &key, json!({})).await;
    assert_eq!(
        refused.status,
        StatusCode::TOO_MANY_REQUESTS,
        "{}",
        refused.text
    );
    let wait: u64 = refused.headers["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!((1..=20).contains(&wait), "{wait}");
    // The operator's joins are not the join key's.
    let by_operator = join(&app, &id, TOKEN, json!({})).await;
    assert_eq!(
        by_operator.status,
        StatusCode::CREATED,
        "{}",
        by_operator.text
    );
}

async fn an_idle_session_is_abandoned_and_kept(store: Store) {
    let app = app(store).await;
    let (id, key) = scenario(&app, json!({"abandon_after": 1})).await;
    let idle = join(&app, &id, &key, json!({"participant": "idle"})).await;
    let busy = join(&app, &id, &key, json!({"participant": "busy"})).await;
    let (idle_id, idle_key) = (
        idle.json()["id"].as_str().unwrap().to_owned(),
        idle.json()["session_key"].as_str().unwrap().to_owned(),
    );
    let busy_body = finish(&app, busy.json(), Duration::from_millis(400)).await;
    assert_eq!(
        busy_body["status"], "finished",
        "answers keep a session going"
    );
    tokio::time::sleep(Duration::from_millis(1300)).await;
    let read = call(
        &app,
        Method::GET,
        &format!("/v1/sessions/{idle_id}"),
        &idle_key,
        None,
        None,
    )
    .await;
    assert_eq!(read.json()["status"], "abandoned", "{}", read.text);
    let state = idle.json()["next_query"]["state"].clone();
    let answer = json!({"state": state, "is_subgoal": true});
    let path = format!("/v1/sessions/{idle_id}/answers");
    let refused = call(&app, Method::POST, &path, &idle_key, Some(&answer), None).await;
    assert_eq!(refused.status, StatusCode::CONFLICT, "{}", refused.text);
    assert!(refused.json()["detail"]
        .as_str()
        .unwrap()
        .contains("abandoned"));
    let data = study(&app, &id, "").await;
    let statuses: BTreeSet<(String, String)> = data
        .iter()
        .map(|r| {
            (
                r["participant"].as_str().unwrap().to_owned(),
                r["status"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    assert_eq!(
        statuses,
        BTreeSet::from([
            ("busy".into(), "finished".into()),
            ("idle".into(), "abandoned".into())
        ])
    );
}

/// The study data of scenario `id` as NDJSON rows, with `query`.
async fn study(app: &TestApp, id: &str, query: &str) -> Vec<Value> {
    let path = format!("/v1/scenarios/{id}/sessions{query}");
    let response = call(app, Method::GET, &path, TOKEN, None, None).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    response
        .text
        .lines()
        .map(|line| serde_json::from_str(line).unwrap())
        .collect()
}

async fn a_finished_session_sends_its_participant_on(store: Store) {
    let app = app(store).await;
    let completion = json!({"url": "https://app.prolific.test/submissions/complete?cc=C1AB2&p={participant}&s={session}",
                            "code": "C1AB2"});
    let (id, key) = scenario(&app, json!({"completion": completion})).await;
    let joined = join(&app, &id, &key, json!({"participant": "5f1a b&c"})).await;
    assert!(
        joined.json()["completion"].is_null(),
        "not before it finishes"
    );
    let done = finish(&app, joined.json(), Duration::ZERO).await;
    let session = done["id"].as_str().unwrap();
    assert_eq!(
        done["completion"],
        json!({"url": format!("https://app.prolific.test/submissions/complete?cc=C1AB2&p=5f1a%20b%26c&s={session}"),
               "code": "C1AB2"})
    );
    let key = joined.json()["session_key"].as_str().unwrap();
    let read = call(
        &app,
        Method::GET,
        &format!("/v1/sessions/{session}"),
        key,
        None,
        None,
    )
    .await;
    assert_eq!(read.json()["completion"], done["completion"]);
    let rows = study(&app, &id, "").await;
    assert_eq!(rows[0]["completion_code"], "C1AB2");
    let bad = call(
        &app,
        Method::POST,
        "/v1/scenarios",
        TOKEN,
        Some(&{
            let mut body = museum();
            body["completion"] = json!({"url": "javascript:alert(1)"});
            body
        }),
        None,
    )
    .await;
    assert_eq!(bad.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", bad.text);
    assert_eq!(bad.json()["errors"][0]["pointer"], "/completion/url");
}

async fn a_session_finished_when_it_starts_is_sent_on_at_once(store: Store) {
    let app = app(store).await;
    // The robot's own model as the one human model: no place is
    // unavoidable, so no question is asked.
    let mut body = museum();
    body["humans"] = json!([body["robot"].clone()]);
    body["completion"] = json!({"code": "NOQ1"});
    let created = call(
        &app,
        Method::POST,
        "/v1/scenarios",
        TOKEN,
        Some(&body),
        None,
    )
    .await;
    assert_eq!(created.status, StatusCode::ACCEPTED, "{}", created.text);
    while let implicit_goals::runtime::worker::RunOnce::Computed(_) =
        implicit_goals::runtime::worker::run_once(&app.state)
            .await
            .unwrap()
    {}
    let id = created.json()["id"].as_str().unwrap();
    let key = created.json()["join_key"].as_str().unwrap();
    let joined = join(&app, id, key, json!({})).await;
    assert_eq!(joined.status, StatusCode::CREATED, "{}", joined.text);
    assert_eq!(joined.json()["status"], "finished");
    assert_eq!(
        joined.json()["completion"],
        json!({"url": null, "code": "NOQ1"})
    );
}

async fn a_participant_draws_the_task_only_when_the_scenario_shows_it(store: Store) {
    let app = app(store).await;
    let (id, key) = scenario(&app, json!({"show_drawing": true})).await;
    let own = join(&app, &id, &key, json!({})).await;
    let other = join(&app, &id, &key, json!({})).await;
    assert_eq!(own.json()["show_drawing"], true);
    let session = own.json()["id"].as_str().unwrap();
    let own_key = own.json()["session_key"].as_str().unwrap();
    let other_key = other.json()["session_key"].as_str().unwrap();
    let path = format!("/v1/sessions/{session}/request?models=tabular");
    let drawn = call(&app, Method::GET, &path, own_key, None, None).await;
    assert_eq!(drawn.status, StatusCode::OK, "{}", drawn.text);
    // The robot's model, and nothing of the study's design.
    assert_eq!(drawn.json(), &json!({"robot": museum()["robot"]}));
    let operator = call(&app, Method::GET, &path, TOKEN, None, None).await;
    assert_eq!(operator.json()["humans"], museum()["humans"]);
    let others = call(&app, Method::GET, &path, other_key, None, None).await;
    assert_eq!(others.status, StatusCode::FORBIDDEN, "{}", others.text);

    let (plain, plain_key) = scenario(&app, json!({"show_drawing": false})).await;
    let joined = join(&app, &plain, &plain_key, json!({})).await;
    assert!(
        joined.json().get("show_drawing").is_none(),
        "{}",
        joined.text
    );
    let session = joined.json()["id"].as_str().unwrap();
    let key = joined.json()["session_key"].as_str().unwrap();
    let path = format!("/v1/sessions/{session}/request");
    let refused = call(&app, Method::GET, &path, key, None, None).await;
    assert_eq!(refused.status, StatusCode::FORBIDDEN, "{}", refused.text);
    assert_eq!(kind(&refused), "urn:implicit-goals:problem:forbidden");

    let mut body = museum();
    body["show_drawing"] = json!("yes");
    let bad = call(
        &app,
        Method::POST,
        "/v1/scenarios",
        TOKEN,
        Some(&body),
        None,
    )
    .await;
    assert_eq!(bad.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", bad.text);
    assert_eq!(bad.json()["errors"][0]["pointer"], "/show_drawing");
}

async fn the_study_data_holds_every_participant_and_their_timing(store: Store) {
    let app = app(store).await;
    let (id, key) = scenario(&app, json!({})).await;
    let attributes = json!({"STUDY_ID": "study-9", "SESSION_ID": "s-77"});
    let first = join(
        &app,
        &id,
        &key,
        json!({"participant": "PID-1", "attributes": attributes}),
    )
    .await;
    let finished = finish(&app, first.json(), Duration::from_millis(120)).await;
    let ongoing = join(&app, &id, &key, json!({"participant": "PID-2"})).await;
    let ongoing_id = ongoing.json()["id"].as_str().unwrap().to_owned();

    let rows = study(&app, &id, "").await;
    assert_eq!(rows.len(), 1, "sessions in progress wait for ?status=all");
    let row = &rows[0];
    assert_eq!(row["participant"], "PID-1");
    assert_eq!(row["attributes"], attributes);
    assert_eq!(row["condition"], "default");
    assert_eq!(row["status"], "finished");
    let answers = row["answers"].as_array().unwrap();
    assert!(!answers.is_empty());
    let parse = |v: &Value| {
        time::OffsetDateTime::parse(
            v.as_str().unwrap(),
            &time::format_description::well_known::Rfc3339,
        )
        .unwrap()
    };
    let mut shown_before = parse(&finished["created_at"]);
    for answer in answers {
        assert_eq!(answer["response_ms"], 120);
        let (asked, answered) = (parse(&answer["asked_at"]), parse(&answer["answered_at"]));
        assert!(
            asked >= shown_before - time::Duration::milliseconds(1),
            "{answer}"
        );
        assert!(
            answered - asked >= time::Duration::milliseconds(100),
            "{answer}"
        );
        shown_before = answered;
    }

    let all = study(&app, &id, "?status=all").await;
    let ids: BTreeSet<&str> = all.iter().map(|r| r["id"].as_str().unwrap()).collect();
    assert!(
        ids.contains(ongoing_id.as_str()) && ids.len() == 2,
        "{all:?}"
    );

    let secret = app
        .state
        .store
        .scenario_keys(&id)
        .await
        .unwrap()
        .unwrap()
        .secret
        .unwrap();
    let masked = study(&app, &id, "?participants=pseudonymised&status=all").await;
    let published: BTreeSet<&str> = masked
        .iter()
        .map(|r| r["participant"].as_str().unwrap())
        .collect();
    assert_eq!(
        published,
        BTreeSet::from([
            pseudonym(&secret, "PID-1").as_str(),
            pseudonym(&secret, "PID-2").as_str()
        ])
    );
    let again = study(&app, &id, "?participants=pseudonymised&status=all").await;
    assert_eq!(masked, again, "pseudonyms are stable");
    let omitted = study(&app, &id, "?participants=omit").await;
    assert!(omitted[0].get("participant").is_none(), "{}", omitted[0]);
    assert_eq!(
        study(&app, &id, "?participants=as_given&status=all").await,
        study(&app, &id, "?status=all").await
    );

    let by_answer = study(&app, &id, "?shape=answers").await;
    assert_eq!(by_answer.len(), answers.len());
    for (position, (row, answer)) in by_answer.iter().zip(answers).enumerate() {
        assert_eq!(row["session"], finished["id"]);
        assert_eq!(row["participant"], "PID-1");
        assert_eq!(row["position"], position);
        assert_eq!(row["state"], answer["state"]);
        assert_eq!(row["answer"], "no");
        assert_eq!(row["asked_at"], answer["asked_at"]);
        assert_eq!(row["response_ms"], 120);
        assert!(row["replaced_at"].is_null());
        let label = &finished["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["state"] == answer["state"])
            .unwrap()["label"];
        assert_eq!(&row["label"], label);
    }
    let path = format!("/v1/scenarios/{id}/sessions?shape=answers&participants=omit");
    let csv = call(&app, Method::GET, &path, TOKEN, None, Some("text/csv")).await;
    let mut reader = csv::Reader::from_reader(csv.body.as_slice());
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(
        header,
        [
            "session",
            "condition",
            "position",
            "state",
            "label",
            "answer",
            "asked",
            "asked_at",
            "answered_at",
            "response_ms",
            "replaced_at"
        ]
    );
    assert_eq!(reader.records().count(), answers.len());
    let path = format!("/v1/scenarios/{id}/sessions");
    let csv = call(&app, Method::GET, &path, TOKEN, None, Some("text/csv")).await;
    let mut reader = csv::Reader::from_reader(csv.body.as_slice());
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    for column in [
        "participant",
        "attributes",
        "condition",
        "status",
        "consented_at",
        "completion_code",
    ] {
        assert!(header.iter().any(|h| h == column), "{column} in {header:?}");
    }
    let bad = call(
        &app,
        Method::GET,
        &format!("{path}?participants=hidden"),
        TOKEN,
        None,
        None,
    )
    .await;
    assert_eq!(bad.status, StatusCode::BAD_REQUEST, "{}", bad.text);
}
