//! Answers: out of order, repeated and contradicting, refused before the
//! computation, concurrent on one session, and retried after a dropped
//! request.

use std::time::Duration;

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals::store::records::{Recorded, RecordedAnswer};
use implicit_goals::store::steps::StepRecord;
use implicit_goals::views::status::Status;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::json;

use crate::harness::{on_both_stores, spawn_app, spawn_app_with, Store};

on_both_stores!(
    answers_out_of_order_and_repeats,
    queued_sessions_take_no_answers,
    concurrent_answers_to_one_session_serialize,
    a_retry_after_a_dropped_answer_is_a_repeat,
    answers_taking_turns_agree_with_the_store,
);

async fn answers_out_of_order_and_repeats(store: Store) {
    let app = spawn_app(store).await;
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

async fn queued_sessions_take_no_answers(store: Store) {
    let mut app = spawn_app_with(store, Settings::default(), false).await;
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

async fn concurrent_answers_to_one_session_serialize(store: Store) {
    let app = std::sync::Arc::new(spawn_app(store).await);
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

/// An answer whose request is dropped while it waits for its commit (a
/// timeout, a client gone) is still committed before a retry reads the
/// session: the immediate retry of the same answer is a 200 repeat, and
/// the session holds it once.
async fn a_retry_after_a_dropped_answer_is_a_repeat(store: Store) {
    let app = spawn_app(store).await;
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

/// PostgreSQL's side of an answer, under a busy commit queue: of answers
/// committed together at one position of one session (as other
/// processes may send them) exactly one is stored and the others are
/// stale, answers to a missing session are gone, and each is checked as
/// if it were alone. (SQLite has one process, whose session lock orders
/// the answers to a session before they reach the store.)
#[tokio::test]
async fn answers_committed_together_are_each_checked_at_their_position() {
    if !implicit_goals_testkit::postgres::available() {
        return;
    }
    let app = spawn_app(Store::Postgres).await;
    let mut ids = Vec::new();
    for _ in 0..3 {
        let id = app.create(&museum()).await;
        app.wait_computed(&id).await;
        ids.push(id);
    }
    let answer = |session: &str, position: usize, state: &str| RecordedAnswer {
        session: session.to_owned(),
        position,
        state: state.to_owned(),
        change: implicit_goals::request::AnswerChange::Add(
            implicit_goals_core::strategy::knowledge::Answer::No,
        ),
        asked: false,
        status: Status::AwaitingAnswer,
        step: StepRecord::Ask {
            candidate: 0,
            expected_remaining_cost: 1.0,
            asked_so_far: position + 1,
            steps_a_no_saves: None,
        },
        analysis: None,
        warnings: None,
        expires_at: None,
        abandons_at: None,
        response_ms: None,
        tallied_in: None,
    };
    let commit_together = |answers: Vec<RecordedAnswer>| {
        let store = app.state.store.clone();
        async move {
            let tasks: Vec<_> = answers
                .into_iter()
                .map(|a| {
                    let store = store.clone();
                    tokio::spawn(async move { store.record_answer(a).await.unwrap() })
                })
                .collect();
            let mut recorded = Vec::new();
            for task in tasks {
                recorded.push(task.await.unwrap());
            }
            recorded
        }
    };
    let states = ["bridge", "centre", "square"];
    let mut first = Vec::new();
    for id in &ids {
        for state in states {
            first.push(answer(id, 0, state));
        }
    }
    first.push(answer("no-such-session", 0, "bridge"));
    let recorded = commit_together(first).await;
    for (i, id) in ids.iter().enumerate() {
        let of_session = &recorded[3 * i..3 * i + 3];
        let stored = of_session
            .iter()
            .filter(|r| **r == Recorded::Stored)
            .count();
        assert_eq!(stored, 1, "{id}: {of_session:?}");
        assert!(of_session
            .iter()
            .all(|r| matches!(r, Recorded::Stored | Recorded::Stale)));
    }
    assert_eq!(recorded[9], Recorded::Gone);

    // Position 1 is stored after each session's first answer, whatever
    // its state; position 0 again is stale.
    let stored_first: Vec<&str> = ids
        .iter()
        .enumerate()
        .map(|(i, _)| {
            states[recorded[3 * i..3 * i + 3]
                .iter()
                .position(|r| *r == Recorded::Stored)
                .unwrap()]
        })
        .collect();
    let mut second = Vec::new();
    for (id, taken) in ids.iter().zip(&stored_first) {
        let other = states.iter().find(|s| *s != taken).unwrap();
        second.push(answer(id, 1, other));
        second.push(answer(id, 0, other));
    }
    let recorded = commit_together(second).await;
    for pair in recorded.chunks(2) {
        assert_eq!(pair, [Recorded::Stored, Recorded::Stale]);
    }
    assert_eq!(app.count_rows("answers").await, 6);
    for (id, taken) in ids.iter().zip(&stored_first) {
        let session = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
        assert_eq!(session["answers"][0]["state"], *taken, "{session}");
    }
}

/// A session's next answer starts from the row its last answer (or a
/// read) left while its planner is cached, and reads the session again
/// once it is not: with room for one planner, two sessions answered in
/// turns (twice in a row, then alternately) evict each other's planner.
/// Every answer's body is what a read of the session gives, and a deleted
/// session takes no answer although it was read just before.
async fn answers_taking_turns_agree_with_the_store(store: Store) {
    let settings = Settings {
        planner_cache: 1,
        ..Settings::default()
    };
    let app = spawn_app_with(store, settings, false).await;
    let ids = [app.create(&grid()).await, app.create(&grid()).await];
    let mut bodies = Vec::new();
    for id in &ids {
        bodies.push(app.wait_computed(id).await);
    }
    let turns = [0, 0, 1, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1];
    let mut answered = [0; 2];
    for (turn, &i) in turns.iter().enumerate() {
        if bodies[i]["status"] != "awaiting_answer" {
            continue;
        }
        let state = bodies[i]["next_query"]["state"]
            .as_str()
            .unwrap()
            .to_owned();
        let response = app.answer(&ids[i], &state, turn % 3 == 1).await;
        assert_eq!(
            response.status,
            StatusCode::OK,
            "turn {turn}: {}",
            response.text
        );
        let read = app.get(&format!("/v1/sessions/{}", ids[i])).await;
        assert_eq!(response.json(), read.json(), "turn {turn}");
        answered[i] += 1;
        bodies[i] = response.json().clone();
    }
    for (i, body) in bodies.iter().enumerate() {
        assert_eq!(body["answers"].as_array().unwrap().len(), answered[i]);
        assert!(answered[i] >= 2, "session {i} took {} answers", answered[i]);
    }

    // A session read (and so kept for its next answer), then deleted,
    // takes no answer.
    let id = app.create(&grid()).await;
    let body = app.wait_computed(&id).await;
    let state = body["next_query"]["state"].as_str().unwrap().to_owned();
    assert_eq!(app.get(&format!("/v1/sessions/{id}")).await.json(), &body);
    assert_eq!(
        app.delete(&format!("/v1/sessions/{id}")).await.status,
        StatusCode::NO_CONTENT
    );
    let refused = app.answer(&id, &state, false).await;
    assert_eq!(refused.status, StatusCode::NOT_FOUND, "{}", refused.text);
}
