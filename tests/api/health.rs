//! Liveness, readiness and the served OpenAPI document; a database out of
//! reach is a 503 to retry, never a 500.

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store};

on_both_stores!(
    health_readiness_and_the_openapi_document,
    readiness_reflects_the_database,
    a_database_out_of_reach_is_a_503_to_retry_never_a_500,
);

async fn health_readiness_and_the_openapi_document(store: Store) {
    let app = spawn_app(store).await;
    assert_eq!(app.get("/healthz").await.json()["status"], "ok");
    assert_eq!(app.get("/readyz").await.json()["status"], "ready");
    let doc = app.get("/openapi.yaml").await;
    assert_eq!(doc.status, StatusCode::OK);
    assert!(doc.text.starts_with("openapi: 3.1"));
    assert!(doc.headers.contains_key("x-request-id"));
}

async fn readiness_reflects_the_database(store: Store) {
    let app = spawn_app_with(store, Settings::default(), false).await;
    assert_eq!(app.get("/readyz").await.status, StatusCode::OK);
    app.state.store.close().await;
    let down = app.get("/readyz").await;
    assert_eq!(
        down.status,
        StatusCode::SERVICE_UNAVAILABLE,
        "{}",
        down.text
    );
    assert_eq!(down.content_type, "application/problem+json");
    // Liveness does not depend on the database.
    assert_eq!(app.get("/healthz").await.status, StatusCode::OK);
}

async fn a_database_out_of_reach_is_a_503_to_retry_never_a_500(store: Store) {
    let app = spawn_app(store).await;
    let id = app.create(&museum()).await;
    app.state.store.close().await;
    for path in [
        format!("/v1/sessions/{id}"),
        format!("/v1/sessions/{id}/query"),
        format!("/v1/sessions/{id}/policy"),
        "/readyz".to_owned(),
    ] {
        let response = app.get(&path).await;
        assert_eq!(response.status, StatusCode::SERVICE_UNAVAILABLE, "{path}");
        assert_eq!(response.headers["retry-after"], "1", "{path}");
    }
    let answer = app.answer(&id, "bridge", true).await;
    assert_eq!(answer.status, StatusCode::SERVICE_UNAVAILABLE);
}
