//! The API token: it guards the `/v1` routes and nothing else.

use axum::http::{Method, StatusCode};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;

use crate::harness::{on_both_stores, spawn_app_with, Store};

on_both_stores!(an_api_token_guards_the_v1_routes_only,);

async fn an_api_token_guards_the_v1_routes_only(store: Store) {
    let settings = Settings {
        api_token: Some("s3cret".into()),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, true).await;
    let body = serde_json::to_vec(&museum()).unwrap();
    let json = ("content-type", "application/json");
    let none = app
        .send_with(Method::POST, "/v1/sessions", &[json], body.clone())
        .await;
    assert_eq!(none.status, StatusCode::UNAUTHORIZED);
    assert_eq!(none.headers["www-authenticate"], "Bearer");
    let wrong = app
        .send_with(
            Method::POST,
            "/v1/sessions",
            &[json, ("authorization", "Bearer s3creT")],
            body.clone(),
        )
        .await;
    assert_eq!(wrong.status, StatusCode::UNAUTHORIZED);
    let right = app
        .send_with(
            Method::POST,
            "/v1/sessions",
            &[json, ("authorization", "Bearer s3cret")],
            body,
        )
        .await;
    assert_eq!(right.status, StatusCode::ACCEPTED);
    let id = right.json()["id"].as_str().unwrap().to_owned();
    let unauthorized_get = app.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(unauthorized_get.status, StatusCode::UNAUTHORIZED);
    assert_eq!(app.get("/healthz").await.status, StatusCode::OK);
    assert_eq!(app.get("/readyz").await.status, StatusCode::OK);
    assert_eq!(app.get("/openapi.yaml").await.status, StatusCode::OK);
    // Without a token configured, no header is needed (every other test).
}
