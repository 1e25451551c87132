//! `GET /metrics` read by a real Prometheus text parser
//! (`prometheus_client`'s, in the pinned venv of `tests/stats`): every
//! metric the service lists is there, and the counters move with traffic
//! on both stores; a path no route matches is one `unmatched` label.

use axum::http::StatusCode;
use implicit_goals_testkit::fixtures::museum;
use implicit_goals_testkit::scipy;
use serde_json::json;

use crate::harness::{on_both_stores, spawn_app, Store};
use crate::scenario_support::*;

on_both_stores!(the_metrics_move_with_traffic);

async fn the_metrics_move_with_traffic(store: Store) {
    let app = spawn_app(store).await;
    let scrape = || async {
        let response = get(&app, "/metrics").await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.text);
        assert!(
            response.content_type.starts_with("text/plain"),
            "{}",
            response.content_type
        );
        response.body
    };
    let before = scrape().await;
    // A session from scratch, answered to its end; a scenario that
    // learns after one finished session; a scan of paths nobody serves.
    let fresh = fresh_session(&app, &museum()).await;
    let sent = drive(&app, &id_of(&fresh), &all_yes).await;
    let mut learning = museum();
    learning["learn"] = json!(true);
    learning["refit_every"] = json!(1);
    let (id, _) = computed_scenario(&app, &learning).await;
    let started = start(&app, &id).await;
    drive(&app, &id_of(&started), &all_no).await;
    prior_reaching(&app, &id, 1).await;
    let scanned = "/wp-admin/setup-config.php";
    assert_eq!(get(&app, scanned).await.status, StatusCode::NOT_FOUND);
    let after = scrape().await;
    let expected = json!({
        "requests": [
            ["POST", "/v1/sessions", "202", 1],
            ["POST", "/v1/sessions", "201", 1],
            ["POST", "/v1/sessions/{id}/answers", "200", sent.answers.len()],
            ["GET", "unmatched", "404", 1],
        ],
        "answers": sent.answers.len() + 1,
        "refits": 1,
        "absent": [scanned],
    });
    let dir = tempfile::tempdir().unwrap();
    let files = [
        dir.path().join("before.txt"),
        dir.path().join("after.txt"),
        dir.path().join("expected.json"),
    ];
    std::fs::write(&files[0], before).unwrap();
    std::fs::write(&files[1], after).unwrap();
    std::fs::write(&files[2], serde_json::to_vec(&expected).unwrap()).unwrap();
    scipy::check("check_metrics.py", &[&files[0], &files[1], &files[2]]);
}
