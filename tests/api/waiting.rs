//! Waiting instead of polling (docs/api.md): `?wait=` and `Prefer: wait`
//! hold a request until the computation ends or the wait runs out, and a
//! conditional wait until the body changes. Computations run when the test
//! says so, so a held request is seen to be woken by the computation's end.

use std::time::{Duration, Instant};

use axum::http::{Method, StatusCode};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store};

on_both_stores!(
    a_held_request_is_answered_when_the_computation_ends,
    a_wait_that_runs_out_answers_as_without_one,
    waits_beyond_25_seconds_are_refused,
    a_wait_preference_is_applied_and_said_so,
    the_request_timeout_does_not_cut_a_legal_wait,
    a_conditional_wait_is_held_until_the_body_changes,
);

async fn a_held_request_is_answered_when_the_computation_ends(store: Store) {
    let app = spawn_app(store).await;
    let id = app.create(&museum()).await;
    let started = Instant::now();
    let path = format!("/v1/sessions/{id}?wait=25");
    let (session, ()) = tokio::join!(
        app.get(&path),
        app.compute_after(Duration::from_millis(300)),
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
        app.compute_after(Duration::from_millis(100)),
    );
    assert_eq!(query.status, StatusCode::OK, "{}", query.text);
    assert!(query.json()["question"].is_string());
}

async fn a_wait_that_runs_out_answers_as_without_one(store: Store) {
    let app = spawn_app(store).await;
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

async fn waits_beyond_25_seconds_are_refused(store: Store) {
    let app = spawn_app(store).await;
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

async fn a_wait_preference_is_applied_and_said_so(store: Store) {
    let app = spawn_app(store).await;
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

async fn the_request_timeout_does_not_cut_a_legal_wait(store: Store) {
    let settings = Settings {
        request_timeout: Duration::from_millis(300),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let id = app.create(&museum()).await;
    let response = app.get(&format!("/v1/sessions/{id}?wait=1")).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    assert_eq!(response.json()["status"], "queued");
}

async fn a_conditional_wait_is_held_until_the_body_changes(store: Store) {
    let app = spawn_app(store).await;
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
        app.compute_after(Duration::from_millis(100)),
    );
    assert!(started.elapsed() < Duration::from_secs(10));
    assert_eq!(changed.status, StatusCode::OK, "{}", changed.text);
    assert_ne!(changed.headers["etag"].to_str().unwrap(), tag);
    // Any change ends the wait: the first is the claim by the worker.
    assert_ne!(changed.json()["status"], "queued");
}
