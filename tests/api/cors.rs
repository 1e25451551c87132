//! CORS: preflights and responses allow the configured origins only.

use axum::http::Method;
use implicit_goals::settings::Settings;

use crate::harness::{on_both_stores, spawn_app_with, Store};

on_both_stores!(cors_allows_the_configured_origins,);

async fn cors_allows_the_configured_origins(store: Store) {
    let settings = Settings {
        cors_origins: vec!["http://front.test".into()],
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, true).await;
    let preflight = app
        .send_with(
            Method::OPTIONS,
            "/v1/sessions",
            &[
                ("origin", "http://front.test"),
                ("access-control-request-method", "POST"),
            ],
            Vec::new(),
        )
        .await;
    assert_eq!(
        preflight.headers["access-control-allow-origin"],
        "http://front.test"
    );
    let other = app
        .send_with(
            Method::GET,
            "/healthz",
            &[("origin", "http://elsewhere.test")],
            Vec::new(),
        )
        .await;
    assert!(!other.headers.contains_key("access-control-allow-origin"));
    let allowed = app
        .send_with(
            Method::GET,
            "/healthz",
            &[("origin", "http://front.test")],
            Vec::new(),
        )
        .await;
    assert_eq!(
        allowed.headers["access-control-allow-origin"],
        "http://front.test"
    );
}
