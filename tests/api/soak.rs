//! Memory stays flat over many sessions: `cargo test --release --test api
//! soak -- --ignored --nocapture` creates, computes, answers and deletes
//! 100,000 museum sessions through the real router and a real SQLite file,
//! and reports the process's resident memory along the way. Not run by
//! default (minutes, not seconds); the figures are in BENCHMARKS.md.

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use http_body_util::BodyExt;
use implicit_goals::runtime::worker::run_once;
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use serde_json::{json, Value};
use tower::ServiceExt;

use crate::harness::{spawn_app_with, Store, TestApp};

const SESSIONS: usize = 100_000;

/// Resident memory of this process, in KiB.
fn rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux /proc");
    status
        .lines()
        .find_map(|line| line.strip_prefix("VmRSS:"))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("a VmRSS line")
}

/// One request straight through the router (no spec check: speed).
async fn call(
    app: &TestApp,
    method: Method,
    path: &str,
    body: Option<&Value>,
) -> (StatusCode, Value) {
    let mut request = Request::builder().method(method).uri(path);
    if body.is_some() {
        request = request.header("content-type", "application/json");
    }
    let body = body.map_or_else(Vec::new, |b| serde_json::to_vec(b).unwrap());
    let response = (app.router.clone())
        .oneshot(request.body(Body::from(body)).unwrap())
        .await
        .unwrap();
    let status = response.status();
    let bytes = response.into_body().collect().await.unwrap().to_bytes();
    (
        status,
        serde_json::from_slice(&bytes).unwrap_or(Value::Null),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "minutes long; run by hand for BENCHMARKS.md"]
async fn memory_stays_flat_over_100k_sessions() {
    let app = spawn_app_with(Store::Sqlite, Settings::default(), false).await;
    let body = museum();
    let mut samples = Vec::new();
    for i in 1..=SESSIONS {
        let (status, created) = call(&app, Method::POST, "/v1/sessions", Some(&body)).await;
        assert_eq!(status, StatusCode::ACCEPTED);
        let id = created["id"].as_str().unwrap().to_owned();
        run_once(&app.state).await.unwrap();
        let path = format!("/v1/sessions/{id}");
        let (_, mut session) = call(&app, Method::GET, &path, None).await;
        while let Some(state) = session["next_query"]["state"].as_str().map(str::to_owned) {
            let answer = json!({"state": state, "is_subgoal": i % 2 == 0});
            let (status, next) = call(
                &app,
                Method::POST,
                &format!("{path}/answers"),
                Some(&answer),
            )
            .await;
            assert_eq!(status, StatusCode::OK, "{next}");
            session = next;
        }
        assert_eq!(session["status"], "finished");
        let (status, _) = call(&app, Method::DELETE, &path, None).await;
        assert_eq!(status, StatusCode::NO_CONTENT);
        if i % 10_000 == 0 {
            let (live, planners) = app.state.live.len();
            println!(
                "{i} sessions: RSS {} KiB, {live} live ({planners} planners)",
                rss_kib()
            );
            samples.push(rss_kib());
        }
    }
    let (at_10k, at_100k) = (samples[0], *samples.last().unwrap());
    assert!(
        at_100k <= at_10k + at_10k / 5 + 8 * 1024,
        "memory grew from {at_10k} KiB at 10k sessions to {at_100k} KiB at 100k"
    );
    assert_eq!(
        app.state.live.len(),
        (0, 0),
        "deleted sessions left live state"
    );
}
