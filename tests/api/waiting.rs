//! Waiting instead of polling, event streams, conditional waits and
//! idempotent creation (docs/api.md), through the real router over a real
//! SQLite file. Computations run when the test says so (`run_once`), so a
//! held request is seen to be woken by the computation's end.

use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use http_body_util::BodyExt;
use implicit_goals::app::Settings;
use implicit_goals::worker::run_once;
use serde_json::{json, Value};
use tower::ServiceExt;

use crate::helpers::{grid, museum, reopen_app, spawn_app, spawn_app_with, TestApp};

/// Computes the queued sessions after `delay`.
async fn compute_after(app: &TestApp, delay: Duration) {
    tokio::time::sleep(delay).await;
    while let implicit_goals::worker::RunOnce::Computed(_) = run_once(&app.state).await.unwrap() {}
}

#[tokio::test]
async fn a_held_request_is_answered_when_the_computation_ends() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let started = Instant::now();
    let path = format!("/v1/sessions/{id}?wait=25");
    let (session, ()) = tokio::join!(
        app.get(&path),
        compute_after(&app, Duration::from_millis(300)),
    );
    let elapsed = started.elapsed();
    assert_eq!(session.status, StatusCode::OK, "{}", session.text);
    assert_eq!(session.json()["status"], "awaiting_answer");
    assert!(
        elapsed >= Duration::from_millis(300),
        "answered before the end: {elapsed:?}"
    );
    assert!(elapsed < Duration::from_secs(10), "woken late: {elapsed:?}");

    let id = app.create(&museum()).await;
    let path = format!("/v1/sessions/{id}/query?wait=25");
    let (query, ()) = tokio::join!(
        app.get(&path),
        compute_after(&app, Duration::from_millis(100)),
    );
    assert_eq!(query.status, StatusCode::OK, "{}", query.text);
    assert!(query.json()["question"].is_string());
}

#[tokio::test]
async fn a_wait_that_runs_out_answers_as_without_one() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let started = Instant::now();
    let session = app.get(&format!("/v1/sessions/{id}?wait=1")).await;
    assert!(started.elapsed() >= Duration::from_secs(1));
    assert_eq!(session.status, StatusCode::OK);
    assert_eq!(session.json()["status"], "queued");
    let query = app.get(&format!("/v1/sessions/{id}/query?wait=0.5")).await;
    assert_eq!(query.status, StatusCode::ACCEPTED);
    assert_eq!(query.headers["retry-after"], "1");
}

#[tokio::test]
async fn waits_beyond_25_seconds_are_refused() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    for path in [
        format!("/v1/sessions/{id}"),
        format!("/v1/sessions/{id}/query"),
    ] {
        for bad in ["26", "-1", "soon", "25.01"] {
            let response = app.get(&format!("{path}?wait={bad}")).await;
            assert_eq!(
                response.status,
                StatusCode::BAD_REQUEST,
                "{path} wait={bad}"
            );
            assert_eq!(response.headers["content-type"], "application/problem+json");
            assert!(response.json()["detail"].as_str().unwrap().contains("wait"));
        }
    }
}

#[tokio::test]
async fn a_wait_preference_is_applied_and_said_so() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let started = Instant::now();
    let response = (app.send_with(
        Method::GET,
        &format!("/v1/sessions/{id}"),
        &[("prefer", "wait=1")],
        vec![],
    ))
    .await;
    assert!(started.elapsed() >= Duration::from_secs(1));
    assert_eq!(response.status, StatusCode::OK);
    assert_eq!(response.headers["preference-applied"], "wait=1");
    let response = app
        .send_with(
            Method::GET,
            &format!("/v1/sessions/{id}/query"),
            &[("prefer", "wait=0")],
            vec![],
        )
        .await;
    assert_eq!(response.headers["preference-applied"], "wait=0");
}

#[tokio::test]
async fn the_request_timeout_does_not_cut_a_legal_wait() {
    let settings = Settings {
        request_timeout: Duration::from_millis(300),
        ..Settings::default()
    };
    let app = spawn_app_with(settings, false).await;
    let id = app.create(&museum()).await;
    let response = app.get(&format!("/v1/sessions/{id}?wait=1")).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    assert_eq!(response.json()["status"], "queued");
}

#[tokio::test]
async fn a_conditional_wait_is_held_until_the_body_changes() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let path = format!("/v1/sessions/{id}");
    let first = app.get(&path).await;
    let tag = first.headers["etag"].to_str().unwrap().to_owned();
    // Nothing changes: a 304 once the wait is over.
    let started = Instant::now();
    let unchanged = app
        .send_with(
            Method::GET,
            &format!("{path}?wait=1"),
            &[("if-none-match", &tag)],
            vec![],
        )
        .await;
    assert!(started.elapsed() >= Duration::from_secs(1));
    assert_eq!(unchanged.status, StatusCode::NOT_MODIFIED);
    // The session changes: the new body, before the wait is over.
    let started = Instant::now();
    let held = format!("{path}?wait=25");
    let condition = [("if-none-match", tag.as_str())];
    let (changed, ()) = tokio::join!(
        app.send_with(Method::GET, &held, &condition, vec![]),
        compute_after(&app, Duration::from_millis(100)),
    );
    assert!(started.elapsed() < Duration::from_secs(10));
    assert_eq!(changed.status, StatusCode::OK, "{}", changed.text);
    assert_ne!(changed.headers["etag"].to_str().unwrap(), tag);
    // Any change ends the wait: the first is the claim by the worker.
    assert_ne!(changed.json()["status"], "queued");
}

/// An open event stream, read event by event.
struct Events {
    body: Body,
    buffer: String,
}

impl Events {
    async fn open(app: &TestApp, id: &str, last_event_id: Option<&str>) -> Events {
        let mut request = Request::builder().uri(format!("/v1/sessions/{id}/events"));
        if let Some(last) = last_event_id {
            request = request.header("last-event-id", last);
        }
        let response = (app.router.clone())
            .oneshot(request.body(Body::empty()).unwrap())
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        assert_eq!(response.headers()["content-type"], "text/event-stream");
        Events {
            body: response.into_body(),
            buffer: String::new(),
        }
    }

    /// The next event as (name, id, data), `None` once the stream ended.
    async fn next(&mut self) -> Option<(String, u64, Value)> {
        loop {
            if let Some(end) = self.buffer.find("\n\n") {
                let block: String = self.buffer.drain(..end + 2).collect();
                let field = |name: &str| {
                    block
                        .lines()
                        .find_map(|line| line.strip_prefix(name))
                        .map(str::to_owned)
                };
                let Some(event) = field("event:") else {
                    continue; // a keep-alive comment
                };
                let id = field("id:").unwrap().trim().parse().unwrap();
                let data = serde_json::from_str(field("data:").unwrap().trim()).unwrap();
                return Some((event.trim().to_owned(), id, data));
            }
            let frame = tokio::time::timeout(Duration::from_secs(20), self.body.frame())
                .await
                .expect("an event within 20 s")?
                .unwrap();
            if let Ok(data) = frame.into_data() {
                self.buffer.push_str(std::str::from_utf8(&data).unwrap());
            }
        }
    }
}

#[tokio::test]
async fn events_follow_a_whole_session_and_resume_after_a_reconnect() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    let (name, first_id, data) = events.next().await.unwrap();
    assert_eq!(
        (name.as_str(), data),
        ("progress", Value::Null),
        "queued: no progress yet"
    );
    compute_after(&app, Duration::ZERO).await;
    let (mut name, mut last_id, mut data) = events.next().await.unwrap();
    assert!(last_id > first_id);
    let mut asked = 0;
    while name == "query" {
        asked += 1;
        let state = data["state"].as_str().unwrap().to_owned();
        assert_eq!(
            data["question"],
            json!(format!(
                "Do you want the route to pass through {}?",
                data["label"].as_str().unwrap()
            ))
        );
        if asked == 1 {
            // A reconnect gets the current state again, numbered on.
            let mut again = Events::open(&app, &id, Some("41")).await;
            let (name, id, resent) = again.next().await.unwrap();
            assert_eq!((name.as_str(), id), ("query", 42));
            assert_eq!(resent, data);
        }
        let answered = app.answer(&id, &state, true).await;
        assert_eq!(answered.status, StatusCode::OK, "{}", answered.text);
        let (next_name, next_id, next_data) = events.next().await.unwrap();
        assert!(next_id > last_id, "ids grow");
        (name, last_id, data) = (next_name, next_id, next_data);
    }
    assert!(asked > 0);
    assert_eq!(name, "outcome");
    let policy = app.get(&format!("/v1/sessions/{id}/policy")).await;
    assert_eq!(&data, policy.json());
    assert!(
        events.next().await.is_none(),
        "the stream ends after the outcome"
    );
}

#[tokio::test]
async fn a_deleted_session_ends_its_stream_with_expired() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    assert_eq!(events.next().await.unwrap().0, "progress");
    assert_eq!(
        app.delete(&format!("/v1/sessions/{id}")).await.status,
        StatusCode::NO_CONTENT
    );
    let (name, _, data) = events.next().await.unwrap();
    assert_eq!((name.as_str(), data), ("expired", json!({})));
    assert!(events.next().await.is_none());
    let missing = (app.router.clone())
        .oneshot(
            Request::builder()
                .uri(format!("/v1/sessions/{id}/events"))
                .body(Body::empty())
                .unwrap(),
        )
        .await
        .unwrap();
    assert_eq!(missing.status(), StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn an_idempotent_create_survives_a_restart() {
    let mut app = spawn_app().await;
    let dir = app.take_dir();
    let database = app.database.clone();
    let first = post(&app, "order-17", &museum()).await;
    assert_eq!(first.status, StatusCode::ACCEPTED);
    let id = first.json()["id"].as_str().unwrap().to_owned();
    drop(app);
    let app = reopen_app(Settings::default(), &database).await;
    let repeat = post(&app, "order-17", &museum()).await;
    assert_eq!(repeat.status, StatusCode::ACCEPTED, "{}", repeat.text);
    assert_eq!(repeat.json()["id"], json!(id));
    assert_eq!(
        repeat.headers["location"],
        format!("/v1/sessions/{id}").as_str()
    );
    assert_eq!(repeat.headers["retry-after"], "1");
    let other_body = post(&app, "order-17", &grid()).await;
    assert_eq!(other_body.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(
        other_body.headers["content-type"],
        "application/problem+json"
    );
    let other_key = post(&app, "order-18", &museum()).await;
    assert_ne!(other_key.json()["id"], json!(id));
    for bad in [String::new(), "has space".into(), "k".repeat(256)] {
        let bytes = serde_json::to_vec(&museum()).unwrap();
        let headers = [
            ("content-type", "application/json"),
            ("idempotency-key", bad.as_str()),
        ];
        let response = app
            .send_with(Method::POST, "/v1/sessions", &headers, bytes)
            .await;
        assert_eq!(response.status, StatusCode::BAD_REQUEST, "key {bad:?}");
    }
    // One session per key: two created in all.
    assert_eq!(app.count_rows("sessions").await, 2);
    drop(dir);
}

/// `POST /v1/sessions` with an `Idempotency-Key`.
async fn post(app: &TestApp, key: &str, body: &Value) -> crate::helpers::TestResponse {
    let bytes = serde_json::to_vec(body).unwrap();
    let headers = [
        ("content-type", "application/json"),
        ("idempotency-key", key),
    ];
    app.send_with(Method::POST, "/v1/sessions", &headers, bytes)
        .await
}

#[tokio::test]
async fn a_failed_computation_ends_its_stream_with_failed() {
    let settings = Settings {
        computation_timeout: Duration::ZERO,
        ..Settings::default()
    };
    let app = spawn_app_with(settings, false).await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    assert_eq!(events.next().await.unwrap().0, "progress");
    compute_after(&app, Duration::ZERO).await;
    let (name, _, data) = events.next().await.unwrap();
    assert_eq!(name, "failed");
    let session = app.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(data, json!({"failure": session.json()["failure"]}));
    assert!(data["failure"].as_str().unwrap().contains("time budget"));
    assert!(events.next().await.is_none());
}

#[tokio::test]
async fn an_expiring_session_ends_its_stream_with_expired() {
    let settings = Settings {
        session_ttl: Some(Duration::from_millis(500)),
        ..Settings::default()
    };
    let app = spawn_app_with(settings, false).await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    assert_eq!(events.next().await.unwrap().0, "progress");
    let started = Instant::now();
    let (name, _, data) = events.next().await.unwrap();
    assert_eq!((name.as_str(), data), ("expired", json!({})));
    assert!(started.elapsed() < Duration::from_secs(5));
    assert!(events.next().await.is_none());
}
