//! Event streams (`/v1/sessions/{id}/events`): a whole session event by
//! event, a reconnect that resumes, and the end of a stream when its session
//! finishes, fails, expires or is deleted.

use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Request, StatusCode};
use http_body_util::BodyExt;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};
use tower::ServiceExt;

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store, TestApp};

on_both_stores!(
    events_follow_a_whole_session_and_resume_after_a_reconnect,
    a_deleted_session_ends_its_stream_with_expired,
    a_failed_computation_ends_its_stream_with_failed,
    an_expiring_session_ends_its_stream_with_expired,
);

/// An open event stream, read event by event.
pub(crate) struct Events {
    body: Body,
    buffer: String,
}

impl Events {
    async fn open(app: &TestApp, id: &str, last_event_id: Option<&str>) -> Events {
        Events::at(app, &format!("/v1/sessions/{id}/events"), last_event_id).await
    }

    /// The stream at `path`.
    pub(crate) async fn at(app: &TestApp, path: &str, last_event_id: Option<&str>) -> Events {
        let mut request = Request::builder().uri(path);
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
    pub(crate) async fn next(&mut self) -> Option<(String, u64, Value)> {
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

async fn events_follow_a_whole_session_and_resume_after_a_reconnect(store: Store) {
    let app = spawn_app(store).await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    let (name, first_id, data) = events.next().await.unwrap();
    assert_eq!(
        (name.as_str(), data),
        ("progress", Value::Null),
        "queued: no progress yet"
    );
    app.compute_after(Duration::ZERO).await;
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

async fn a_deleted_session_ends_its_stream_with_expired(store: Store) {
    let app = spawn_app(store).await;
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

async fn a_failed_computation_ends_its_stream_with_failed(store: Store) {
    let settings = Settings {
        computation_timeout: Duration::ZERO,
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    assert_eq!(events.next().await.unwrap().0, "progress");
    app.compute_after(Duration::ZERO).await;
    let (name, _, data) = events.next().await.unwrap();
    assert_eq!(name, "failed");
    let session = app.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(data, json!({"failure": session.json()["failure"]}));
    assert!(data["failure"].as_str().unwrap().contains("time budget"));
    assert!(events.next().await.is_none());
}

async fn an_expiring_session_ends_its_stream_with_expired(store: Store) {
    let settings = Settings {
        session_ttl: Some(Duration::from_millis(500)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let id = app.create(&museum()).await;
    let mut events = Events::open(&app, &id, None).await;
    assert_eq!(events.next().await.unwrap().0, "progress");
    let started = Instant::now();
    let (name, _, data) = events.next().await.unwrap();
    assert_eq!((name.as_str(), data), ("expired", json!({})));
    assert!(started.elapsed() < Duration::from_secs(5));
    assert!(events.next().await.is_none());
}
