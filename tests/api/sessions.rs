//! Sessions from creation to their policy: the planning core's outcome
//! for every truth set, deletion, a restart that resumes from the store, and
//! the request a session gives back, as posted or in the tabular form.

use axum::http::StatusCode;
use implicit_goals::request::parse_session_request;
use implicit_goals::settings::Settings;
use implicit_goals::views::lexicon::Lexicon;
use implicit_goals::views::step::step_view;
use implicit_goals_core::{Budget, Planner, Step};
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};

use crate::harness::{on_both_stores, reopen_app, spawn_app, Store, TestApp};

on_both_stores!(
    a_session_goes_from_queued_to_its_policy,
    every_truth_set_gets_the_core_s_outcome,
    deleting_a_session,
    a_restarted_app_resumes_from_the_store,
    a_session_gives_back_its_request,
    the_request_route_gives_imported_models_in_the_tabular_form,
);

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
                answers.push((candidate, truth.contains(&id.as_str()).into()));
                asked.push(id);
            }
            Step::Finished(_) => {
                let view = step_view(&Lexicon::of(&planner), &step, answers.len()).unwrap();
                return (asked, serde_json::to_value(view.outcome).unwrap());
            }
        }
    }
}

/// Drives a session over HTTP, answering for `truth`; returns the states asked and the outcome.
async fn drive(app: &TestApp, id: &str, truth: &[&str]) -> (Vec<String>, Value) {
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

async fn a_session_goes_from_queued_to_its_policy(store: Store) {
    let app = spawn_app(store).await;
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

async fn every_truth_set_gets_the_core_s_outcome(store: Store) {
    let app = spawn_app(store).await;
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

async fn deleting_a_session(store: Store) {
    let app = spawn_app(store).await;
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

async fn a_restarted_app_resumes_from_the_store(store: Store) {
    let mut app = spawn_app(store).await;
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
    let restarted = reopen_app(Settings::default(), &database).await;
    let resumed = restarted.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(resumed.json(), &after_one);
    let (mut asked_rest, outcome) = drive(&restarted, &id, &[]).await;
    let (expected_asked, expected) = reference_outcome(&grid(), &[]);
    let mut all = vec![asked];
    all.append(&mut asked_rest);
    assert_eq!(all, expected_asked);
    assert_eq!(outcome, expected);
}

/// The request a session was created with comes back as posted.
async fn a_session_gives_back_its_request(store: Store) {
    let app = spawn_app(store).await;
    let id = app.create(&museum()).await;
    let request = app.get(&format!("/v1/sessions/{id}/request")).await;
    assert_eq!(request.status, StatusCode::OK);
    assert_eq!(request.json(), &museum());
    let missing = app.get("/v1/sessions/no-such-session/request").await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
}

async fn the_request_route_gives_imported_models_in_the_tabular_form(store: Store) {
    let app = spawn_app(store).await;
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
