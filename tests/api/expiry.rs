//! Session lifetimes and the session cap: an answer moves the expiry on,
//! expired sessions are gone and swept, and they leave room under the cap.

use std::time::Duration;

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::Value;

use crate::harness::{on_both_stores, spawn_app_with, Store};

on_both_stores!(
    sessions_expire_unless_answered_and_are_deleted,
    the_session_cap_is_a_clear_503_and_expired_sessions_do_not_count,
);

async fn sessions_expire_unless_answered_and_are_deleted(store: Store) {
    let settings = Settings {
        // Long enough for a computation on a loaded machine.
        session_ttl: Some(Duration::from_millis(2000)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, true).await;
    let sweeper = tokio::spawn(implicit_goals::runtime::expiry::run(app.state.clone()));
    let id = app.create(&museum()).await;
    let session = app.wait_computed(&id).await;
    let expiry = |s: &Value| {
        time::OffsetDateTime::parse(
            s["expires_at"].as_str().expect("an expiry"),
            &time::format_description::well_known::Rfc3339,
        )
        .unwrap()
    };
    let created = expiry(&session);
    assert!(created > time::OffsetDateTime::now_utc(), "{session}");
    // An answer moves the expiry on.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let first = session["next_query"]["state"].as_str().unwrap().to_owned();
    let answered = app.answer(&id, &first, false).await.json().clone();
    assert!(expiry(&answered) > created, "{answered}");
    // Untouched past its lifetime, it is gone, and the sweeper deletes it.
    tokio::time::sleep(Duration::from_millis(2600)).await;
    let gone = app.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(gone.status, StatusCode::NOT_FOUND, "{}", gone.text);
    let mut left = i64::MAX;
    for _ in 0..100 {
        left = app.count_rows("sessions").await;
        if left == 0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(left, 0, "the sweeper left expired sessions");
    app.state.shutdown.cancel();
    sweeper.await.unwrap();
}

async fn the_session_cap_is_a_clear_503_and_expired_sessions_do_not_count(store: Store) {
    let settings = Settings {
        max_sessions: 2,
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let first = app.create(&museum()).await;
    app.create(&museum()).await;
    let full = app.post("/v1/sessions", &museum()).await;
    assert_eq!(
        full.status,
        StatusCode::SERVICE_UNAVAILABLE,
        "{}",
        full.text
    );
    assert!(full.json()["detail"]
        .as_str()
        .unwrap()
        .contains("maximum of 2 sessions"));
    let deleted = app.delete(&format!("/v1/sessions/{first}")).await;
    assert_eq!(deleted.status, StatusCode::NO_CONTENT);
    app.create(&museum()).await;
    // Sessions past their expiry leave room even before they are swept.
    let short = Settings {
        max_sessions: 1,
        session_ttl: Some(Duration::from_millis(100)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, short, false).await;
    app.create(&museum()).await;
    tokio::time::sleep(Duration::from_millis(150)).await;
    app.create(&museum()).await;
    // A lifetime shorter than the request itself: the 202 still carries
    // the body of the session it stored.
    let fleeting = Settings {
        session_ttl: Some(Duration::from_millis(1)),
        ..Settings::default()
    };
    let app = spawn_app_with(store, fleeting, false).await;
    for _ in 0..20 {
        let created = app.post("/v1/sessions", &museum()).await;
        assert_eq!(created.status, StatusCode::ACCEPTED, "{}", created.text);
        assert_eq!(created.json()["status"], "queued");
    }
}
