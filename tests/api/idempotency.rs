//! Idempotent creation: one session per `Idempotency-Key`, across a
//! restart; a key reused for another body, or a malformed key, is refused.

use axum::http::{Method, StatusCode};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};

use crate::harness::{on_both_stores, reopen_app, spawn_app, Store, TestApp, TestResponse};

on_both_stores!(an_idempotent_create_survives_a_restart,);

async fn an_idempotent_create_survives_a_restart(store: Store) {
    let mut app = spawn_app(store).await;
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
async fn post(app: &TestApp, key: &str, body: &Value) -> TestResponse {
    let bytes = serde_json::to_vec(body).unwrap();
    let headers = [
        ("content-type", "application/json"),
        ("idempotency-key", key),
    ];
    app.send_with(Method::POST, "/v1/sessions", &headers, bytes)
        .await
}
