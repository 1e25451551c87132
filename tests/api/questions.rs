//! Questions in words: each query's question and explanation, word for
//! word, and the list of every candidate's words.

use axum::http::StatusCode;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::json;

use crate::harness::{on_both_stores, spawn_app, Store};

on_both_stores!(
    queries_come_with_questions_and_explanations_in_words,
    every_candidate_has_the_words_it_is_asked_in,
);

/// Questions in words (docs/api.md, Questions), word for word: the museum's first
/// question, the counting explanation, and with names on the human models
/// the explanation that lists them; `GET …/query` says the same.
async fn queries_come_with_questions_and_explanations_in_words(store: Store) {
    let app = spawn_app(store).await;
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

/// Every candidate's words are those its `next_query` has when asked.
async fn every_candidate_has_the_words_it_is_asked_in(store: Store) {
    let app = spawn_app(store).await;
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
