//! Entity tags on sessions: `ETag` and `If-None-Match` follow the body,
//! and every session route asks the browser to revalidate.

use axum::http::{Method, StatusCode};
use implicit_goals_testkit::fixtures::museum;

use crate::harness::{on_both_stores, spawn_app, Store};

on_both_stores!(session_tags_change_exactly_when_the_body_does,);

/// `ETag` and `If-None-Match` on the session (docs/api.md): the tag is stable
/// while the body is, a 304 names it, and an answer changes both.
async fn session_tags_change_exactly_when_the_body_does(store: Store) {
    let app = spawn_app(store).await;
    let id = app.create(&museum()).await;
    app.wait_computed(&id).await;
    let path = format!("/v1/sessions/{id}");
    let first = app.get(&path).await;
    let tag = first.headers["etag"].to_str().unwrap().to_owned();
    assert!(tag.starts_with('"') && tag.ends_with('"'), "{tag}");
    // A browser revalidates before reusing a body, so a reload never
    // serves a stale session from its cache.
    for route in ["", "/query", "/policy", "/questions", "/request"] {
        let response = app.get(&format!("{path}{route}")).await;
        assert_eq!(response.headers["cache-control"], "no-cache", "{route}");
    }
    let again = app.get(&path).await;
    assert_eq!(again.headers["etag"], tag.as_str());
    assert_eq!(again.body, first.body);
    for condition in [
        tag.clone(),
        format!("W/{tag}"),
        format!("\"other\", {tag}"),
        "*".into(),
    ] {
        let cached = app
            .send_with(
                Method::GET,
                &path,
                &[("if-none-match", &condition)],
                Vec::new(),
            )
            .await;
        assert_eq!(cached.status, StatusCode::NOT_MODIFIED, "{condition}");
        assert!(cached.body.is_empty());
        assert_eq!(cached.headers["etag"], tag.as_str());
    }
    let other = app
        .send_with(
            Method::GET,
            &path,
            &[("if-none-match", "\"0000\"")],
            Vec::new(),
        )
        .await;
    assert_eq!(other.status, StatusCode::OK);
    app.answer(&id, "centre", false).await;
    let changed = app
        .send_with(Method::GET, &path, &[("if-none-match", &tag)], Vec::new())
        .await;
    assert_eq!(changed.status, StatusCode::OK, "the body changed");
    assert_ne!(changed.headers["etag"], tag.as_str());
}
