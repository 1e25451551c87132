//! Sessions through the real router: creation, validation, answers,
//! policies, restarts, limits, expiry and the route set.

use std::time::Duration;

use crate::helpers::{self, grid, museum, spawn_app, spawn_app_with, spec, template_of};
use axum::http::{Method, StatusCode};
use implicit_goals::api::ROUTES;
use implicit_goals::app::Settings;
use implicit_goals::request::parse_session_request;
use implicit_goals::session::step_view;
use implicit_goals_core::{Budget, Planner, Step};
use serde_json::{json, Value};

/// Default settings but for the computation budget.
fn with_budget(budget: Budget) -> Settings {
    Settings {
        budget,
        ..Settings::default()
    }
}

/// The outcome the planning core gives in-process for a truth set, asking
/// in the strategy's order.
fn reference_outcome(body: &Value, truth: &[&str]) -> (Vec<String>, Value) {
    let (_, problem) = parse_session_request(
        &serde_json::to_vec(body).unwrap(),
        &implicit_goals_core::SizeLimits::default(),
    )
    .unwrap();
    let mut planner = Planner::analyze(problem, Budget::default(), &mut |_, _, _| Ok(())).unwrap();
    let mut answers = Vec::new();
    let mut asked = Vec::new();
    loop {
        let step = planner.step(&answers, None).unwrap();
        match step {
            Step::Ask { candidate, .. } => {
                let id = planner.task().states[planner.analysis().candidates[candidate] as usize]
                    .id
                    .clone();
                answers.push((candidate, truth.contains(&id.as_str())));
                asked.push(id);
            }
            Step::Finished(_) => {
                let view = step_view(&planner, &step, answers.len());
                return (asked, serde_json::to_value(view.outcome).unwrap());
            }
        }
    }
}

/// Drives a session over HTTP, answering for `truth`; returns the states asked and the outcome.
async fn drive(app: &helpers::TestApp, id: &str, truth: &[&str]) -> (Vec<String>, Value) {
    let session = app.get(&format!("/v1/sessions/{id}")).await;
    let answered_before = session.json()["answers"].as_array().unwrap().len();
    let mut asked = Vec::new();
    loop {
        let query = app.get(&format!("/v1/sessions/{id}/query")).await;
        if query.status == StatusCode::CONFLICT {
            let policy = app.get(&format!("/v1/sessions/{id}/policy")).await;
            assert_eq!(policy.status, StatusCode::OK, "{}", policy.text);
            return (asked, policy.json().clone());
        }
        assert_eq!(query.status, StatusCode::OK, "{}", query.text);
        let state = query.json()["state"].as_str().unwrap().to_owned();
        assert_eq!(query.json()["asked_so_far"], answered_before + asked.len());
        let response = app
            .answer(id, &state, truth.contains(&state.as_str()))
            .await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.text);
        asked.push(state);
    }
}

#[tokio::test]
async fn a_session_goes_from_queued_to_its_policy() {
    let app = spawn_app().await;
    let response = app.post("/v1/sessions", &museum()).await;
    assert_eq!(response.status, StatusCode::ACCEPTED);
    let id = response.json()["id"].as_str().unwrap().to_owned();
    assert_eq!(response.headers["location"], format!("/v1/sessions/{id}"));
    assert_eq!(response.json()["status"], "queued");
    assert_eq!(
        response.json()["options"],
        json!({"achievement": "possible", "discount": 0.95, "strategy": "optimal"})
    );
    for field in [
        "candidates",
        "unachievable",
        "maximal_sets",
        "expected_cost",
        "next_query",
        "outcome",
        "failure",
    ] {
        assert!(
            response.json()[field].is_null(),
            "{field} is known before computing"
        );
    }
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "awaiting_answer");
    assert_eq!(session["candidates"].as_array().unwrap().len(), 4);
    assert_eq!(session["maximal_sets"].as_array().unwrap().len(), 2);
    assert_eq!(session["expected_cost"]["strategy"], 1.5);
    assert_eq!(session["progress"]["phase"], "strategy");
    let (asked, outcome) = drive(&app, &id, &["bridge"]).await;
    let (expected_asked, expected_outcome) = reference_outcome(&museum(), &["bridge"]);
    assert_eq!(asked, expected_asked);
    assert_eq!(outcome, expected_outcome);
    assert_eq!(outcome["kind"], "achievable");
    let session = app.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(session.json()["status"], "finished");
    assert_eq!(session.json()["outcome"], outcome);
    assert!(session.json()["next_query"].is_null());
}

#[tokio::test]
async fn every_truth_set_gets_the_core_s_outcome() {
    let app = spawn_app().await;
    for body in [museum(), grid()] {
        let id = app.create(&body).await;
        let session = app.wait_computed(&id).await;
        let candidates: Vec<String> = session["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["state"].as_str().unwrap().to_owned())
            .collect();
        app.delete(&format!("/v1/sessions/{id}")).await;
        // Every truth set over the first few candidates, the rest false.
        let n = candidates.len().min(4);
        for bits in 0..(1u32 << n) {
            let truth: Vec<&str> = (0..n)
                .filter(|i| bits & (1 << i) != 0)
                .map(|i| candidates[i].as_str())
                .collect();
            let id = app.create(&body).await;
            app.wait_computed(&id).await;
            let (asked, outcome) = drive(&app, &id, &truth).await;
            let (expected_asked, expected) = reference_outcome(&body, &truth);
            assert_eq!(asked, expected_asked, "truth {truth:?}");
            assert_eq!(outcome, expected, "truth {truth:?}");
        }
    }
}

#[tokio::test]
async fn answers_out_of_order_and_repeats() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    app.wait_computed(&id).await;
    // Not the asked candidate: any unknown one is fine.
    let first = app.answer(&id, "square", true).await;
    assert_eq!(first.status, StatusCode::OK);
    assert_eq!(
        first.json()["answers"],
        json!([{"state": "square", "is_subgoal": true}])
    );
    assert_eq!(first.json()["next_query"]["asked_so_far"], 1);
    // The same answer again is a no-op.
    let again = app.answer(&id, "square", true).await;
    assert_eq!(again.status, StatusCode::OK);
    assert_eq!(again.json()["answers"].as_array().unwrap().len(), 1);
    // A contradicting one is a conflict.
    let conflict = app.answer(&id, "square", false).await;
    assert_eq!(conflict.status, StatusCode::CONFLICT);
    // A state that is not a candidate is a 422 pointing at `state`.
    let invalid = app.answer(&id, "hotel", true).await;
    assert_eq!(invalid.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(invalid.json()["errors"][0]["pointer"], "/state");
    // The policy is not there while questions remain.
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/policy")).await.status,
        StatusCode::CONFLICT
    );
    // Confirm both exclusive routes: infeasible.
    app.answer(&id, "bridge", true).await;
    let last = app.answer(&id, "centre", true).await;
    assert_eq!(last.status, StatusCode::OK);
    assert_eq!(last.json()["status"], "finished");
    let outcome = &last.json()["outcome"];
    assert_eq!(outcome["kind"], "infeasible");
    assert_eq!(outcome["confirmed"], json!(["bridge", "centre", "square"]));
    assert_eq!(outcome["unachievable_core"], json!(["bridge", "centre"]));
    assert!(outcome["best_effort"]["policy"]["rules"].is_array());
    // Finished: no query, no new answers, but repeats stay no-ops.
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/query")).await.status,
        StatusCode::CONFLICT
    );
    assert_eq!(
        app.answer(&id, "street", true).await.status,
        StatusCode::CONFLICT
    );
    assert_eq!(app.answer(&id, "centre", true).await.status, StatusCode::OK);
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/policy")).await.json(),
        outcome
    );
}

#[tokio::test]
async fn queued_sessions_take_no_answers() {
    let mut app = spawn_app_with(Settings::default(), false).await;
    let id = app.create(&museum()).await;
    let query = app.get(&format!("/v1/sessions/{id}/query")).await;
    assert_eq!(query.status, StatusCode::ACCEPTED);
    assert_eq!(query.headers["retry-after"], "1");
    assert_eq!(
        app.answer(&id, "bridge", true).await.status,
        StatusCode::CONFLICT
    );
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/policy")).await.status,
        StatusCode::CONFLICT
    );
    app.start_worker();
    assert_eq!(app.wait_computed(&id).await["status"], "awaiting_answer");
}

#[tokio::test]
async fn validation_errors_point_at_the_field() {
    let app = spawn_app().await;
    let mut body = museum();
    body["humans"][1]["transitions"][2]["outcomes"] = json!({"square": 0.5});
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(
        response.json()["errors"][0]["pointer"],
        "/humans/1/transitions/2/outcomes"
    );
    let mut body = museum();
    body["options"] = json!({"discount": 2});
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.json()["errors"][0]["pointer"], "/options/discount");
    let mut body = museum();
    body["robot"]["colour"] = json!("red");
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(response.json()["errors"][0]["message"]
        .as_str()
        .unwrap()
        .contains("colour"));
    let mut body = museum();
    body["humans"] = json!("everyone");
    let response = app.post("/v1/sessions", &body).await;
    assert_eq!(response.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(response.json()["errors"][0]["pointer"], "/humans");
    let mut body = museum();
    body["options"] = json!({"priors": {"square": 0.9, "hotel": 0.2}, "costs": {"museum": 2}});
    let id = app.create(&body).await;
    let session = app.wait_computed(&id).await;
    let warnings = session["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert_eq!(
        session["options"]["priors"],
        json!({"square": 0.9, "hotel": 0.2})
    );
}

#[tokio::test]
async fn malformed_requests_get_problem_bodies() {
    let settings = Settings {
        body_limit: 64 * 1024,
        ..Settings::default()
    };
    let app = spawn_app_with(settings, true).await;
    type Case<'a> = (Method, &'a str, Option<&'a str>, Vec<u8>, StatusCode);
    #[rustfmt::skip]
    let cases: Vec<Case> = vec![
        (Method::POST, "/v1/sessions", Some("application/json"), b"{\"robot\": ".to_vec(), StatusCode::BAD_REQUEST),
        (Method::POST, "/v1/sessions", Some("application/json"), b"{\"robot\": 1".to_vec(), StatusCode::BAD_REQUEST),
        (Method::POST, "/v1/sessions", Some("application/json"), Vec::new(), StatusCode::BAD_REQUEST),
        (Method::POST, "/v1/sessions", Some("text/plain"), b"{}".to_vec(), StatusCode::UNSUPPORTED_MEDIA_TYPE),
        (Method::POST, "/v1/sessions", None, b"{}".to_vec(), StatusCode::UNSUPPORTED_MEDIA_TYPE),
        (Method::POST, "/v1/sessions", Some("application/json"), b"{}".to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions", Some("application/json"), b"[1, 2]".to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions", Some("application/json"), vec![b' '; 100 * 1024], StatusCode::PAYLOAD_TOO_LARGE),
        (Method::POST, "/v1/sessions", Some("application/json"), vec![0xff, 0xfe], StatusCode::BAD_REQUEST),
        (Method::GET, "/v1/nothing", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/no-such-session", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/bad%20id", None, Vec::new(), StatusCode::BAD_REQUEST),
        (Method::GET, "/v1/sessions/aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa", None, Vec::new(), StatusCode::BAD_REQUEST),
        (Method::PUT, "/v1/sessions", Some("application/json"), b"{}".to_vec(), StatusCode::METHOD_NOT_ALLOWED),
        (Method::PATCH, "/healthz", None, Vec::new(), StatusCode::METHOD_NOT_ALLOWED),
        (Method::DELETE, "/v1/sessions/unknown", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/unknown/query", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::GET, "/v1/sessions/unknown/policy", None, Vec::new(), StatusCode::NOT_FOUND),
        (Method::POST, "/v1/sessions/unknown/answers", Some("application/json"), br#"{"state": "a", "is_subgoal": true}"#.to_vec(), StatusCode::NOT_FOUND),
        (Method::POST, "/v1/sessions/unknown/answers", Some("application/json"), br#"{"state": "a"}"#.to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions/unknown/answers", Some("application/json"), br#"{"state": "a", "is_subgoal": "yes"}"#.to_vec(), StatusCode::UNPROCESSABLE_ENTITY),
        (Method::POST, "/v1/sessions/unknown/answers", Some("text/csv"), b"a,1".to_vec(), StatusCode::UNSUPPORTED_MEDIA_TYPE),
    ];
    for (method, path, content_type, body, expected) in cases {
        let response = app.send(method.clone(), path, content_type, body).await;
        assert_eq!(
            response.status, expected,
            "{method} {path}: {}",
            response.text
        );
        assert!(response
            .content_type
            .starts_with("application/problem+json"));
    }
}

#[tokio::test]
async fn deleting_a_session() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    app.wait_computed(&id).await;
    app.answer(&id, "bridge", false).await;
    assert_eq!(
        app.delete(&format!("/v1/sessions/{id}")).await.status,
        StatusCode::NO_CONTENT
    );
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}")).await.status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        app.delete(&format!("/v1/sessions/{id}")).await.status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        app.answer(&id, "centre", false).await.status,
        StatusCode::NOT_FOUND
    );
}

#[tokio::test]
async fn budgets_fail_sessions_with_a_reason() {
    // Past the product budget an ordered policy answers; past the memory
    // bound on its chain too, the session fails and says why.
    let mut settings = Settings::default();
    settings.budget.product_states = 2;
    settings.budget.chain_states = 2;
    let app = spawn_app_with(settings, true).await;
    let id = app.create(&museum()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "failed");
    assert!(
        session["failure"]
            .as_str()
            .unwrap()
            .contains("product model exceeds"),
        "{session}"
    );
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/query")).await.status,
        StatusCode::CONFLICT
    );
    assert_eq!(
        app.answer(&id, "bridge", true).await.status,
        StatusCode::CONFLICT
    );

    let settings = Settings {
        computation_timeout: Duration::ZERO,
        ..Settings::default()
    };
    let app = spawn_app_with(settings, true).await;
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "failed");
    assert!(
        session["failure"].as_str().unwrap().contains("time budget"),
        "{session}"
    );
}

#[tokio::test]
async fn a_restarted_app_resumes_from_the_store() {
    let mut app = spawn_app().await;
    let database = app.database.clone();
    let id = app.create(&grid()).await;
    let before = app.wait_computed(&id).await;
    let asked = before["next_query"]["state"].as_str().unwrap().to_owned();
    app.answer(&id, &asked, false).await;
    let after_one = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
    // A new app over the same file: nothing in memory, nothing recomputed.
    // The old one must let go of the file first.
    let _dir = app.take_dir();
    drop(app);
    let restarted = helpers::reopen_app(Settings::default(), &database).await;
    let resumed = restarted.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(resumed.json(), &after_one);
    let (mut asked_rest, outcome) = drive(&restarted, &id, &[]).await;
    let (expected_asked, expected) = reference_outcome(&grid(), &[]);
    let mut all = vec![asked];
    all.append(&mut asked_rest);
    assert_eq!(all, expected_asked);
    assert_eq!(outcome, expected);
}

#[tokio::test]
async fn concurrent_answers_to_one_session_serialize() {
    let app = std::sync::Arc::new(spawn_app().await);
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    let candidates: Vec<String> = session["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["state"].as_str().unwrap().to_owned())
        .collect();
    let mut tasks = Vec::new();
    for state in candidates.into_iter().take(4) {
        let (app, id) = (app.clone(), id.clone());
        tasks.push(tokio::spawn(async move {
            app.answer(&id, &state, false).await.status
        }));
    }
    let mut ok = 0;
    for task in tasks {
        let status = task.await.unwrap();
        assert!(
            status == StatusCode::OK || status == StatusCode::CONFLICT,
            "{status}"
        );
        ok += (status == StatusCode::OK) as usize;
    }
    let session = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
    assert_eq!(
        session["answers"].as_array().unwrap().len(),
        ok,
        "every acknowledged answer is stored"
    );
}

#[tokio::test]
async fn health_readiness_and_the_openapi_document() {
    let app = spawn_app().await;
    assert_eq!(app.get("/healthz").await.json()["status"], "ok");
    assert_eq!(app.get("/readyz").await.json()["status"], "ready");
    let doc = app.get("/openapi.yaml").await;
    assert_eq!(doc.status, StatusCode::OK);
    assert!(doc.text.starts_with("openapi: 3.1"));
    assert!(doc.headers.contains_key("x-request-id"));
}

#[tokio::test]
async fn the_router_and_openapi_yaml_have_the_same_routes() {
    let mut documented: Vec<(String, String)> = Vec::new();
    for (path, item) in spec()["paths"].as_object().unwrap() {
        for method in ["get", "post", "put", "patch", "delete"] {
            if item.get(method).is_some() {
                documented.push((method.to_owned(), path.clone()));
            }
        }
    }
    let mut routed: Vec<(String, String)> = ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    documented.sort();
    routed.sort();
    assert_eq!(documented, routed);
    // And the router really serves each of them (no fallback 404 or 405).
    let app = spawn_app().await;
    for (method, path) in ROUTES {
        let concrete = path
            .replace("{id}", "00000000-0000-0000-0000-000000000000")
            .replace("{name}", "app.js");
        assert_eq!(template_of(&concrete), Some(*path));
        let method: Method = method.to_uppercase().parse().unwrap();
        let body = if method == Method::POST {
            b"{}".to_vec()
        } else {
            Vec::new()
        };
        let response = app
            .send(method.clone(), &concrete, Some("application/json"), body)
            .await;
        assert_ne!(
            response.status,
            StatusCode::METHOD_NOT_ALLOWED,
            "{method} {path}"
        );
        if response.status == StatusCode::NOT_FOUND {
            assert!(
                response.json()["detail"]
                    .as_str()
                    .unwrap()
                    .contains("no session"),
                "{method} {path} is not routed"
            );
        }
    }
}

#[tokio::test]
async fn an_api_token_guards_the_v1_routes_only() {
    let settings = Settings {
        api_token: Some("s3cret".into()),
        ..Settings::default()
    };
    let app = spawn_app_with(settings, true).await;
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

#[tokio::test]
async fn cors_allows_the_configured_origins() {
    let settings = Settings {
        cors_origins: vec!["http://front.test".into()],
        ..Settings::default()
    };
    let app = spawn_app_with(settings, true).await;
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

/// Runs the grid example with a knowledge-state budget that forces a
/// strategy tier, checks the declaration, and resumes it across a restart.
/// Returns the session and the same session under the default budget.
async fn strategy_tier_survives_a_restart(
    knowledge_states: usize,
    declared: &str,
) -> (Value, Value) {
    let tight = || {
        with_budget(Budget {
            knowledge_states,
            ..Budget::default()
        })
    };
    let mut app = spawn_app_with(tight(), true).await;
    let database = app.database.clone();
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "awaiting_answer", "{session}");
    let warnings = session["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains(declared)),
        "{warnings:?}"
    );
    let full = spawn_app().await;
    let full_id = full.create(&grid()).await;
    let full_session = full.wait_computed(&full_id).await;
    // One answer, a restart, and the planner resumes in the same tier.
    let first = session["next_query"]["state"].as_str().unwrap().to_owned();
    let after = app.answer(&id, &first, false).await.json().clone();
    let _dir = app.take_dir();
    drop(app);
    let restarted = helpers::reopen_app(tight(), &database).await;
    let resumed = restarted
        .get(&format!("/v1/sessions/{id}"))
        .await
        .json()
        .clone();
    assert_eq!(resumed["next_query"], after["next_query"]);
    assert_eq!(resumed["warnings"], after["warnings"]);
    // Answer "no" to everything: the session finishes.
    let mut current = resumed;
    while current["status"] == "awaiting_answer" {
        let state = current["next_query"]["state"].as_str().unwrap().to_owned();
        let next = restarted.answer(&id, &state, false).await;
        assert_eq!(next.status, StatusCode::OK, "{}", next.text);
        current = next.json().clone();
    }
    assert_eq!(current["status"], "finished", "{current}");
    (session, full_session)
}

#[tokio::test]
async fn the_reduced_strategy_is_declared_and_survives_a_restart() {
    // A tenth of this (the full search's share) is too little for the grid
    // example; the reduced search fits and keeps expected costs exact.
    let (session, full) =
        strategy_tier_survives_a_restart(200, "exceeded 20 knowledge states").await;
    assert_eq!(session["expected_cost"], full["expected_cost"]);
}

#[tokio::test]
async fn the_approximate_strategy_is_declared_and_survives_a_restart() {
    let (session, full) = strategy_tier_survives_a_restart(10, "approximate strategy").await;
    let cost = |s: &Value, k: &str| s["expected_cost"][k].as_f64().unwrap();
    assert_eq!(cost(&session, "query_all"), cost(&full, "query_all"));
    assert!(cost(&session, "strategy") >= cost(&full, "strategy"));
    assert!(cost(&session, "strategy") <= cost(&session, "query_all"));
}

#[tokio::test]
async fn sessions_expire_unless_answered_and_are_deleted() {
    let settings = Settings {
        // Long enough for a computation on a loaded machine.
        session_ttl: Some(Duration::from_millis(2000)),
        ..Settings::default()
    };
    let app = spawn_app_with(settings, true).await;
    let sweeper = tokio::spawn(implicit_goals::expiry::run(app.state.clone()));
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

#[tokio::test]
async fn the_session_cap_is_a_clear_503_and_expired_sessions_do_not_count() {
    let settings = Settings {
        max_sessions: 2,
        ..Settings::default()
    };
    let app = spawn_app_with(settings, false).await;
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
    let app = spawn_app_with(short, false).await;
    app.create(&museum()).await;
    tokio::time::sleep(Duration::from_millis(150)).await;
    app.create(&museum()).await;
    // A lifetime shorter than the request itself: the 202 still carries
    // the body of the session it stored.
    let fleeting = Settings {
        session_ttl: Some(Duration::from_millis(1)),
        ..Settings::default()
    };
    let app = spawn_app_with(fleeting, false).await;
    for _ in 0..20 {
        let created = app.post("/v1/sessions", &museum()).await;
        assert_eq!(created.status, StatusCode::ACCEPTED, "{}", created.text);
        assert_eq!(created.json()["status"], "queued");
    }
}

#[tokio::test]
async fn readiness_reflects_the_database() {
    let app = spawn_app_with(Settings::default(), false).await;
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

#[tokio::test]
async fn configured_request_limits_are_422s_at_the_field() {
    let settings = Settings {
        limits: implicit_goals_core::SizeLimits {
            transitions: 2,
            ..Default::default()
        },
        ..Settings::default()
    };
    let app = spawn_app_with(settings, false).await;
    let response = app.post("/v1/sessions", &museum()).await;
    assert_eq!(
        response.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        response.text
    );
    assert_eq!(
        response.json()["errors"][0]["pointer"],
        "/robot/transitions"
    );
}

/// Past the product budget (docs/method.md), an ordered policy answers: declared in
/// `maximal_sets` and the outcome, never worth more than the exact value,
/// its rules by progress along its order, and the same after a restart.
#[tokio::test]
async fn past_the_product_budget_an_ordered_policy_answers() {
    let tight = || {
        with_budget(Budget {
            product_states: 30,
            ..Budget::default()
        })
    };
    let mut app = spawn_app_with(tight(), true).await;
    let database = app.database.clone();
    let id = app.create(&grid()).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(session["status"], "awaiting_answer", "{session}");
    let exact_app = spawn_app().await;
    let exact_id = exact_app.create(&grid()).await;
    let exact = exact_app.wait_computed(&exact_id).await;
    let sets = session["maximal_sets"].as_array().unwrap();
    let exact_sets = exact["maximal_sets"].as_array().unwrap();
    assert_eq!(sets.len(), exact_sets.len());
    let mut ordered = None;
    for (set, best) in sets.iter().zip(exact_sets) {
        assert_eq!(set["states"], best["states"]);
        assert_eq!(best["value_exact"], true, "{best}");
        let (value, optimum) = (
            set["value"].as_f64().unwrap(),
            best["value"].as_f64().unwrap(),
        );
        assert!(value > 0.0 && value <= optimum + 1e-12, "{set} vs {best}");
        if set["value_exact"] == false {
            ordered = Some(set.clone());
        } else {
            assert_eq!(value, optimum);
        }
    }
    let ordered = ordered.expect("a set past a budget of 30 product states");
    // The user wants exactly that set: answer every question accordingly.
    let wanted: Vec<&str> = ordered["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    let mut current = session.clone();
    while current["status"] == "awaiting_answer" {
        let state = current["next_query"]["state"].as_str().unwrap().to_owned();
        let yes = wanted.contains(&state.as_str());
        current = app.answer(&id, &state, yes).await.json().clone();
    }
    let outcome = &current["outcome"];
    assert_eq!(outcome["kind"], "achievable", "{current}");
    assert_eq!(outcome["subgoals"], ordered["states"]);
    assert_eq!(outcome["value_exact"], false);
    assert_eq!(outcome["value"], ordered["value"]);
    let mut order: Vec<&str> = outcome["policy"]["order"]
        .as_array()
        .expect("an ordered policy names its order")
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    order.sort_unstable();
    let mut members = wanted.clone();
    members.sort_unstable();
    assert_eq!(order, members);
    let rules = outcome["policy"]["rules"].as_array().unwrap();
    assert!(!rules.is_empty());
    for rule in rules {
        let progress = rule["progress"].as_u64().expect("rules by progress");
        assert!(progress <= members.len() as u64, "{rule}");
        assert!(rule.get("visited").is_none(), "{rule}");
    }
    let _dir = app.take_dir();
    drop(app);
    let restarted = helpers::reopen_app(tight(), &database).await;
    let policy = restarted.get(&format!("/v1/sessions/{id}/policy")).await;
    assert_eq!(policy.status, StatusCode::OK, "{}", policy.text);
    assert_eq!(policy.json(), outcome);
}

/// An exact outcome's policy has `"order": null` and rules by visited set.
#[tokio::test]
async fn exact_policies_say_they_have_no_order() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let mut current = app.wait_computed(&id).await;
    while current["status"] == "awaiting_answer" {
        let state = current["next_query"]["state"].as_str().unwrap().to_owned();
        current = app.answer(&id, &state, false).await.json().clone();
    }
    let outcome = &current["outcome"];
    assert_eq!(outcome["value_exact"], true, "{current}");
    assert_eq!(outcome["policy"]["order"], Value::Null);
    for rule in outcome["policy"]["rules"].as_array().unwrap() {
        assert!(rule["visited"].is_array(), "{rule}");
    }
}

/// An answer whose request is dropped while it waits for its commit (a
/// timeout, a client gone) is still committed before a retry reads the
/// session: the immediate retry of the same answer is a 200 repeat, and
/// the session holds it once (issue 9, item 7).
#[tokio::test]
async fn a_retry_after_a_dropped_answer_is_a_repeat() {
    let app = spawn_app().await;
    for round in 0..30u64 {
        // Other sessions' answers keep the commit queue busy.
        let mut ids = Vec::new();
        for _ in 0..4 {
            let id = app.create(&museum()).await;
            app.wait_computed(&id).await;
            ids.push(id);
        }
        let busy = |i: usize| app.answer(&ids[i], "centre", false);
        let dropped = async {
            let delay = Duration::from_micros(50 * (round % 10));
            let _ = tokio::time::timeout(delay, app.answer(&ids[0], "bridge", false)).await;
        };
        tokio::join!(busy(1), busy(2), busy(3), dropped);
        let retry = app.answer(&ids[0], "bridge", false).await;
        assert_eq!(
            retry.status,
            StatusCode::OK,
            "round {round}: {}",
            retry.text
        );
        let answers = retry.json()["answers"].as_array().unwrap().clone();
        let bridges = answers.iter().filter(|a| a["state"] == "bridge").count();
        assert_eq!(bridges, 1, "round {round}: {answers:?}");
    }
}

/// Questions in words (docs/api.md, Questions), word for word: the museum's first
/// question, the counting explanation, and with names on the human models
/// the explanation that lists them; `GET …/query` says the same.
#[tokio::test]
async fn queries_come_with_questions_and_explanations_in_words() {
    let app = spawn_app().await;
    let created = app.post("/v1/sessions", &museum()).await;
    assert_eq!(created.status, StatusCode::ACCEPTED);
    assert_eq!(
        created.headers["retry-after"], "1",
        "every 202 says when to retry"
    );
    let id = created.json()["id"].as_str().unwrap().to_owned();
    let session = app.wait_computed(&id).await;
    let query = &session["next_query"];
    assert_eq!(query["state"], "centre", "{session}");
    assert_eq!(
        query["question"],
        "Do you want the route to pass through the city centre?"
    );
    assert_eq!(
        query["explanation"],
        "In 1 of the 2 ways you might see the task, every route to the goal passes the city centre."
    );
    let alone = app.get(&format!("/v1/sessions/{id}/query")).await;
    assert_eq!(alone.json(), query);

    // Named models, and a third that sees the task as the first does (the
    // same support graph: one way of seeing it, its name listed once).
    let mut named = museum();
    let humans = named["humans"].as_array_mut().unwrap();
    humans.push(humans[0].clone());
    for (human, name) in humans.iter_mut().zip([
        "walks over the bridge",
        "walks through the centre",
        "walks over the bridge",
    ]) {
        human["name"] = json!(name);
    }
    named["robot"]["name"] = json!("the city as the assistant knows it");
    let id = app.create(&named).await;
    let session = app.wait_computed(&id).await;
    assert_eq!(
        session["next_query"]["explanation"],
        "Every route to the goal passes the city centre if the task is seen as: walks through the centre.",
        "{session}"
    );
    // Answer "no": the next question, if any, is explained by its names.
    let mut current = app.answer(&id, "centre", false).await.json().clone();
    while current["status"] == "awaiting_answer" {
        let query = &current["next_query"];
        let label = query["label"].as_str().unwrap();
        assert_eq!(
            query["question"],
            format!("Do you want the route to pass through {label}?")
        );
        let explanation = query["explanation"].as_str().unwrap();
        assert!(
            explanation.starts_with(&format!(
                "Every route to the goal passes {label} if the task is seen as: "
            )),
            "{explanation}"
        );
        assert_eq!(
            explanation.matches("walks over the bridge").count(),
            1,
            "{explanation}"
        );
        let state = query["state"].as_str().unwrap().to_owned();
        current = app.answer(&id, &state, false).await.json().clone();
    }
}

/// A model's name has 1 to 128 characters; otherwise a 422 at its field.
#[tokio::test]
async fn names_out_of_range_point_at_their_field() {
    let app = spawn_app().await;
    for (name, pointer) in [
        ("", "/humans/1/name"),
        (&"x".repeat(129)[..], "/humans/1/name"),
    ] {
        let mut body = museum();
        body["humans"][1]["name"] = json!(name);
        let response = app.post("/v1/sessions", &body).await;
        assert_eq!(
            response.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{}",
            response.text
        );
        let errors = response.json()["errors"].as_array().unwrap().clone();
        assert!(errors.iter().any(|e| e["pointer"] == pointer), "{errors:?}");
    }
    let mut body = museum();
    body["robot"]["name"] = json!("é".repeat(128));
    assert_eq!(
        app.post("/v1/sessions", &body).await.status,
        StatusCode::ACCEPTED
    );
}

/// `ETag` and `If-None-Match` on the session (docs/api.md): the tag is stable
/// while the body is, a 304 names it, and an answer changes both.
#[tokio::test]
async fn session_tags_change_exactly_when_the_body_does() {
    let app = spawn_app().await;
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

/// The page and its assets: cacheable, with a policy that allows nothing
/// from elsewhere, reachable without the API token.
#[tokio::test]
async fn the_page_is_served_with_its_policy_and_tags() {
    let settings = Settings {
        api_token: Some("s3cret".into()),
        ..Settings::default()
    };
    let app = spawn_app_with(settings, false).await;
    for path in [
        "/",
        "/assets/app.js",
        "/assets/api.js",
        "/assets/draw.js",
        "/assets/style.css",
        "/assets/examples.json",
    ] {
        let response = app.get(path).await;
        assert_eq!(response.status, StatusCode::OK, "{path}");
        let policy = response.headers["content-security-policy"]
            .to_str()
            .unwrap();
        assert!(policy.contains("default-src 'none'") && policy.contains("script-src 'self'"));
        let tag = response.headers["etag"].to_str().unwrap().to_owned();
        let again = app
            .send_with(Method::GET, path, &[("if-none-match", &tag)], Vec::new())
            .await;
        assert_eq!(again.status, StatusCode::NOT_MODIFIED, "{path}");
    }
    let examples = app.get("/assets/examples.json").await;
    assert_eq!(examples.json()["museum"], museum());
    assert_eq!(examples.json()["grid"], grid());
    assert_eq!(
        app.get("/assets/index.html").await.status,
        StatusCode::NOT_FOUND
    );
    assert_eq!(
        app.get("/assets/nothing.js").await.status,
        StatusCode::NOT_FOUND
    );
}

/// The request a session was created with comes back as posted.
#[tokio::test]
async fn a_session_gives_back_its_request() {
    let app = spawn_app().await;
    let id = app.create(&museum()).await;
    let request = app.get(&format!("/v1/sessions/{id}/request")).await;
    assert_eq!(request.status, StatusCode::OK);
    assert_eq!(request.json(), &museum());
    let missing = app.get("/v1/sessions/no-such-session/request").await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
}

/// Every candidate's words are those its `next_query` has when asked.
#[tokio::test]
async fn every_candidate_has_the_words_it_is_asked_in() {
    let app = spawn_app().await;
    let id = app.create(&grid()).await;
    assert_eq!(
        app.get(&format!("/v1/sessions/{id}/questions"))
            .await
            .status,
        StatusCode::CONFLICT,
        "not before the computation"
    );
    let session = app.wait_computed(&id).await;
    let words = app.get(&format!("/v1/sessions/{id}/questions")).await;
    assert_eq!(words.status, StatusCode::OK);
    let words = words.json().as_array().unwrap().clone();
    let candidates = session["candidates"].as_array().unwrap();
    assert_eq!(words.len(), candidates.len());
    for (w, c) in words.iter().zip(candidates) {
        assert_eq!(w["state"], c["state"]);
        let label = c["label"].as_str().unwrap();
        assert_eq!(
            w["question"],
            json!(format!("Do you want the route to pass through {label}?"))
        );
    }
    // Asked one after another, each next_query says what the list said.
    let mut session = session;
    while let Some(query) = session["next_query"].as_object().cloned() {
        let listed = words.iter().find(|w| w["state"] == query["state"]).unwrap();
        assert_eq!(listed["explanation"], query["explanation"]);
        assert_eq!(listed["question"], query["question"]);
        let state = query["state"].as_str().unwrap();
        session = app.answer(&id, state, false).await.json().clone();
    }
}

#[tokio::test]
async fn the_request_route_gives_imported_models_in_the_tabular_form() {
    let app = spawn_app().await;
    let read = |name: &str| -> Value {
        let path = format!("{}/examples/drn/{name}", env!("CARGO_MANIFEST_DIR"));
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let posted = json!({"robot": read("robot.json"), "humans": read("humans.json")});
    let id = app.create(&posted).await;
    let as_posted = app.get(&format!("/v1/sessions/{id}/request")).await;
    assert_eq!(as_posted.json(), &posted);
    let tabular = app
        .get(&format!("/v1/sessions/{id}/request?models=tabular"))
        .await;
    assert_eq!(tabular.status, StatusCode::OK);
    let robot = &tabular.json()["robot"];
    let states: Vec<&str> = robot["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["id"].as_str().unwrap())
        .collect();
    assert!(states.contains(&"x=1 & y=1"), "{states:?}");
    assert_eq!(robot["start"], "x=0 & y=0");
    assert_eq!(robot["goals"], json!(["x=4 & y=0"]));
    assert!(!robot["transitions"].as_array().unwrap().is_empty());
    // Human models inherit the robot's states; their names stay.
    let human = &tabular.json()["humans"][0];
    assert!(human.get("states").is_none());
    assert_eq!(human["name"], posted["humans"][0]["name"]);
    // Read back as a request, the tabular form is the same problem.
    let again = app.create(tabular.json()).await;
    let (first, second) = (
        app.wait_computed(&id).await,
        app.wait_computed(&again).await,
    );
    for field in [
        "candidates",
        "unachievable",
        "maximal_sets",
        "expected_cost",
        "next_query",
    ] {
        assert_eq!(first[field], second[field], "{field}");
    }
    // A tabular request is the same either way; a bad form is a 400.
    let museum_id = app.create(&museum()).await;
    let plain = app
        .get(&format!("/v1/sessions/{museum_id}/request?models=tabular"))
        .await;
    assert_eq!(plain.json(), &museum());
    let bad = app
        .get(&format!("/v1/sessions/{museum_id}/request?models=yaml"))
        .await;
    assert_eq!(bad.status, StatusCode::BAD_REQUEST);
}

#[tokio::test]
async fn a_database_out_of_reach_is_a_503_to_retry_never_a_500() {
    let app = spawn_app().await;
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
