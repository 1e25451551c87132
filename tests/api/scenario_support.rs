//! What the scenario tests share: requests through the router, scenarios
//! created and computed, sessions started and answered in patterns, the
//! study data read back page by page, and the declared prior checked.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::Duration;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use http_body_util::BodyExt;
use implicit_goals::runtime::worker::{run_once, RunOnce};
use serde_json::{json, Value};
use tower::ServiceExt;

use crate::harness::{TestApp, TestResponse};

// ---------------------------------------------------------------- helpers

/// A request through the real router, not checked against `openapi.yaml`.
pub(crate) async fn call(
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

pub(crate) async fn get(app: &TestApp, path: &str) -> TestResponse {
    call(app, Method::GET, path, &[], None).await
}

pub(crate) async fn post(app: &TestApp, path: &str, body: &Value) -> TestResponse {
    call(app, Method::POST, path, &[], Some(body)).await
}

pub(crate) async fn delete(app: &TestApp, path: &str) -> TestResponse {
    call(app, Method::DELETE, path, &[], None).await
}

/// Computes whatever is queued, here and now (the apps have no worker).
pub(crate) async fn compute(app: &TestApp) {
    while let RunOnce::Computed(_) = run_once(&app.state).await.expect("the store works") {}
}

/// Posts a scenario; its id.
pub(crate) async fn create_scenario(app: &TestApp, body: &Value) -> String {
    let response = post(app, "/v1/scenarios", body).await;
    assert_eq!(response.status, StatusCode::ACCEPTED, "{}", response.text);
    response.json()["id"].as_str().unwrap().to_owned()
}

/// The scenario, read.
pub(crate) async fn scenario(app: &TestApp, id: &str) -> Value {
    let response = get(app, &format!("/v1/scenarios/{id}")).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    response.json().clone()
}

/// A scenario of `body`, computed.
pub(crate) async fn computed_scenario(app: &TestApp, body: &Value) -> (String, Value) {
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
pub(crate) async fn start(app: &TestApp, scenario: &str) -> Value {
    let response = post(app, "/v1/sessions", &json!({"scenario": scenario})).await;
    assert_eq!(response.status, StatusCode::CREATED, "{}", response.text);
    without_key(response.json())
}

/// A created session's body without its `session_key` (after checking it
/// has one).
pub(crate) fn without_key(created: &Value) -> Value {
    let mut body = created.clone();
    let key = body.as_object_mut().unwrap().remove("session_key");
    assert!(
        key.is_some_and(|k| k.is_string()),
        "no session_key in {created}"
    );
    body
}

/// A session, read.
pub(crate) async fn session(app: &TestApp, id: &str) -> Value {
    let response = get(app, &format!("/v1/sessions/{id}")).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    response.json().clone()
}

/// A from-scratch session of `body`, computed.
pub(crate) async fn fresh_session(app: &TestApp, body: &Value) -> Value {
    let response = post(app, "/v1/sessions", body).await;
    assert_eq!(response.status, StatusCode::ACCEPTED, "{}", response.text);
    let id = response.json()["id"].as_str().unwrap().to_owned();
    compute(app).await;
    let read = session(app, &id).await;
    assert_eq!(read["status"], "awaiting_answer", "{read}");
    read
}

pub(crate) async fn answer(app: &TestApp, id: &str, state: &str, yes: bool) -> Value {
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

pub(crate) fn id_of(body: &Value) -> String {
    body["id"].as_str().unwrap().to_owned()
}

/// How a person answers the `i`th question, about `state`.
pub(crate) type Pattern = fn(usize, &str) -> bool;

/// Any way of answering, a [`Pattern`] or a seeded one.
pub(crate) type Answering<'a> = &'a dyn Fn(usize, &str) -> bool;

pub(crate) fn all_yes(_: usize, _: &str) -> bool {
    true
}

pub(crate) fn all_no(_: usize, _: &str) -> bool {
    false
}

pub(crate) fn alternating(i: usize, _: &str) -> bool {
    i.is_multiple_of(2)
}

/// Seeded pseudo-random answers: a hash of the seed, the question's index
/// and its state.
pub(crate) fn seeded(seed: u64) -> impl Fn(usize, &str) -> bool {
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
pub(crate) struct Sent {
    pub(crate) answers: Vec<(String, bool, bool)>,
}

/// Answers a session's questions with `pattern` until it is finished;
/// what was sent.
pub(crate) async fn drive(app: &TestApp, id: &str, pattern: Answering<'_>) -> Sent {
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
pub(crate) fn comparable(body: &Value) -> serde_json::Map<String, Value> {
    let mut map = body.as_object().unwrap().clone();
    for field in [
        "id",
        "created_at",
        "expires_at",
        "scenario",
        "prior_version",
        "condition",
        "session_key",
    ] {
        map.remove(field);
    }
    map
}

/// Asserts two session bodies agree field by field (but for their ids,
/// times and scenario).
pub(crate) fn assert_same_session(of_scenario: &Value, fresh: &Value, context: &str) {
    let mut differences = Vec::new();
    note_differences(of_scenario, fresh, context, &mut differences);
    assert!(differences.is_empty(), "{}", differences.join("\n"));
}

/// Notes where two session bodies differ (but for their ids, times and
/// scenario), one line per field.
pub(crate) fn note_differences(
    of_scenario: &Value,
    fresh: &Value,
    context: &str,
    out: &mut Vec<String>,
) {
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
pub(crate) async fn study(app: &TestApp, scenario: &str, limit: usize) -> Vec<Value> {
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

pub(crate) fn candidate_ids(body: &Value) -> Vec<String> {
    body["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["state"].as_str().unwrap().to_owned())
        .collect()
}

/// The current prior of a scenario, polled until its version is `version`
/// (fitted in the background), or the last one read after about 5 s.
pub(crate) async fn prior_reaching(app: &TestApp, scenario: &str, version: i64) -> Value {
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
pub(crate) fn assert_declared_prior(
    prior: &Value,
    candidates: &[String],
    declared: &HashMap<&str, f64>,
) {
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

/// What the stats should be, recounted from study rows and what was sent.
pub(crate) fn recount(
    rows: &[Value],
    candidates: &[String],
    sent: &HashMap<String, Sent>,
) -> Value {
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

/// Models with `n` candidates the robot cannot honour: every session asks
/// about each of them in turn, and "no" keeps it open until the last.
pub(crate) fn one_question_each(n: usize) -> Value {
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
pub(crate) fn next_state(body: &Value) -> String {
    body["next_query"]["state"]
        .as_str()
        .unwrap_or_else(|| panic!("no next question: {body}"))
        .to_owned()
}
