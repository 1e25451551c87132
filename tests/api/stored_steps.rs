//! A session's step is stored as what the planner computed, and its words
//! are rendered when it is read: a session read back by a process that
//! holds nothing of it is the session as it was answered, on both stores,
//! for sessions on their own and of scenarios under each version of their
//! prior; and rows that hold the step in words, as earlier releases wrote
//! them, read and answer as they did.

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals::store::is_postgres_url;
use implicit_goals_testkit::fixtures::{grid, museum};
use serde_json::{json, Value};

use crate::harness::{on_both_stores, reopen_app, spawn_app, Store, TestApp};
use crate::scenario_support::{
    all_no, all_yes, computed_scenario, drive, id_of, prior_reaching, start, Pattern,
};

on_both_stores!(
    a_session_reads_back_as_it_was_answered,
    sessions_of_a_scenario_read_back_as_they_were_answered,
    rows_holding_words_read_and_answer_as_they_did,
);

/// Runs `$run` on a pool of whichever database `$database` names, with
/// `$sql` the statement as each database says it (PostgreSQL's first).
macro_rules! on_database {
    ($database:expr, $sql:expr, |$query:ident| $run:expr) => {{
        let (postgres, sqlite): (&str, &str) = $sql;
        if is_postgres_url($database) {
            let pool = sqlx::PgPool::connect($database).await.unwrap();
            let $query = sqlx::query_scalar(postgres);
            let out = $run.fetch_optional(&pool).await.unwrap();
            pool.close().await;
            out
        } else {
            let pool = sqlx::SqlitePool::connect($database).await.unwrap();
            let $query = sqlx::query_scalar(sqlite);
            let out = $run.fetch_optional(&pool).await.unwrap();
            pool.close().await;
            out
        }
    }};
}

/// The stored step of session `id`, as JSON.
async fn stored_step(database: &str, id: &str) -> Value {
    let query = "SELECT CAST(step AS TEXT) FROM sessions WHERE id = $1";
    let text: Option<Option<String>> = on_database!(database, (query, query), |q| q.bind(id));
    serde_json::from_str(&text.flatten().expect("a stored step")).unwrap()
}

/// Sets the stored step and results of session `id` (JSON texts).
async fn store_words(database: &str, id: &str, step: &Value, results: Option<&Value>) {
    let sql = (
        "UPDATE sessions SET step = $2::json, results = $3::json WHERE id = $1 RETURNING id",
        "UPDATE sessions SET step = $2, results = $3 WHERE id = $1 RETURNING id",
    );
    let results = results.map(Value::to_string);
    let updated: Option<String> = on_database!(database, sql, |q| q
        .bind(id)
        .bind(step.to_string())
        .bind(results.clone()));
    assert_eq!(updated.as_deref(), Some(id));
}

/// What a stored record must never hold: any of the words a body shows.
fn assert_holds_no_words(stored: &Value, body: &Value) {
    assert!(stored.get("step").is_some(), "not a record: {stored}");
    let text = stored.to_string();
    for words in [
        &body["next_query"]["question"],
        &body["next_query"]["label"],
    ] {
        if let Some(words) = words.as_str() {
            assert!(!text.contains(words), "{stored} holds {words:?}");
        }
    }
    assert!(!text.contains("\"label\""), "{stored} holds labels");
}

/// The app over the same database, with nothing of it in memory.
async fn restarted(app: TestApp) -> (TestApp, Option<tempfile::TempDir>) {
    let mut app = app;
    let (database, dir) = (app.database.clone(), app.take_dir());
    drop(app);
    (reopen_app(Settings::default(), &database).await, dir)
}

/// Answers `id` with `pattern` until finished; after each answer the body
/// it answered with.
async fn answered(app: &TestApp, id: &str, pattern: Pattern) -> Vec<Value> {
    let mut bodies = Vec::new();
    loop {
        let now = app.get(&format!("/v1/sessions/{id}")).await.json().clone();
        let Some(state) = now["next_query"]["state"].as_str() else {
            return bodies;
        };
        let yes = pattern(bodies.len(), state);
        let response = app.answer(id, state, yes).await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.text);
        bodies.push(response.json().clone());
    }
}

async fn a_session_reads_back_as_it_was_answered(store: Store) {
    for (model, pattern) in [
        (museum(), all_yes as Pattern),
        (museum(), all_no),
        (grid(), all_no),
        (grid(), all_yes),
    ] {
        let app = spawn_app(store).await;
        let id = app.create(&model).await;
        let computed = app.wait_computed(&id).await;
        assert_holds_no_words(&stored_step(&app.database, &id).await, &computed);
        // One answer, then a process that holds nothing of the session.
        let first = answered_once(&app, &id, &computed, pattern).await;
        let (app, _dir) = restarted(app).await;
        assert_eq!(app.get(&format!("/v1/sessions/{id}")).await.json(), &first);
        let bodies = answered(&app, &id, pattern).await;
        let last = bodies.last().unwrap_or(&first).clone();
        assert!(last["outcome"].is_object(), "{last}");
        assert_holds_no_words(&stored_step(&app.database, &id).await, &last);
        let (app, _dir2) = restarted(app).await;
        assert_eq!(app.get(&format!("/v1/sessions/{id}")).await.json(), &last);
    }
}

/// The body after answering the open question of `computed` by `pattern`.
async fn answered_once(app: &TestApp, id: &str, computed: &Value, pattern: Pattern) -> Value {
    let state = computed["next_query"]["state"].as_str().unwrap();
    let response = app.answer(id, state, pattern(0, state)).await;
    assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    response.json().clone()
}

async fn sessions_of_a_scenario_read_back_as_they_were_answered(store: Store) {
    let app = spawn_app(store).await;
    let mut body = museum();
    body["learn"] = json!(true);
    body["refit_every"] = json!(2);
    let (scenario, _) = computed_scenario(&app, &body).await;
    let mut sessions = Vec::new();
    for pattern in [all_yes as Pattern, all_no] {
        let started = start(&app, &scenario).await;
        assert_eq!(started["prior_version"], 0);
        let id = id_of(&started);
        assert_holds_no_words(&stored_step(&app.database, &id).await, &started);
        let bodies = answered(&app, &id, pattern).await;
        sessions.push((id, bodies.last().unwrap().clone()));
    }
    prior_reaching(&app, &scenario, 1).await;
    let started = start(&app, &scenario).await;
    assert_eq!(started["prior_version"], 1);
    let id = id_of(&started);
    let first = answered_once(&app, &id, &started, all_yes).await;
    sessions.push((id, first));
    let (app, _dir) = restarted(app).await;
    for (id, body) in &sessions {
        assert_eq!(app.get(&format!("/v1/sessions/{id}")).await.json(), body);
    }
    // The rest of the session under version 1 goes on as it would have.
    let (id, _) = sessions.last().unwrap();
    drive(&app, id, &all_yes).await;
}

/// A body's step and results in words, as rows written before steps were
/// stored as records hold them.
fn in_words(body: &Value) -> (Value, Value) {
    let step = json!({"next_query": body["next_query"], "outcome": body["outcome"]});
    let results = json!({
        "candidates": body["candidates"],
        "unachievable": body["unachievable"],
        "maximal_sets": body["maximal_sets"],
        "expected_cost": body["expected_cost"],
    });
    (step, results)
}

async fn rows_holding_words_read_and_answer_as_they_did(store: Store) {
    let app = spawn_app(store).await;
    let (finished, waiting, reference) = (
        app.create(&grid()).await,
        app.create(&grid()).await,
        app.create(&grid()).await,
    );
    for id in [&finished, &waiting, &reference] {
        app.wait_computed(id).await;
    }
    let finished_body = answered(&app, &finished, all_no).await.pop().unwrap();
    let waiting_body = app
        .get(&format!("/v1/sessions/{waiting}"))
        .await
        .json()
        .clone();
    for (id, body) in [(&finished, &finished_body), (&waiting, &waiting_body)] {
        let (step, results) = in_words(body);
        store_words(&app.database, id, &step, Some(&results)).await;
    }
    let (app, _dir) = restarted(app).await;
    for (id, body) in [(&finished, &finished_body), (&waiting, &waiting_body)] {
        assert_eq!(app.get(&format!("/v1/sessions/{id}")).await.json(), body);
    }
    // Answered now, a row in words goes on exactly as a row of records.
    let old = answered(&app, &waiting, all_no).await;
    let new = answered(&app, &reference, all_no).await;
    let without_id = |body: &Value| {
        let mut body = body.clone();
        for field in ["id", "created_at", "expires_at"] {
            body.as_object_mut().unwrap().remove(field);
        }
        body
    };
    assert_eq!(old.len(), new.len());
    for (old, new) in old.iter().zip(&new) {
        assert_eq!(without_id(old), without_id(new));
    }
}
