//! A scenario's stats are kept, not counted on reading: they must equal a
//! recount of its sessions, done here from the export of every session
//! (`?status=all`) after rounds of random joins, answers (asked and
//! volunteered, timed and not, at 0 ms and at a day), sessions left to be
//! abandoned (some marked by the sweep, some not yet), and deletions of
//! finished, abandoned and waiting sessions. A database whose tallies are
//! rebuilt by the migration, from the rows alone, reads the same.

use std::time::Duration;

use axum::http::{Method, StatusCode};
use implicit_goals::settings::Settings;
use implicit_goals_testkit::fixtures::museum;
use implicit_goals_testkit::recount;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use crate::harness::{on_both_stores, reopen_app, spawn_app, Store, TestApp};
use crate::scenario_support::*;

on_both_stores!(
    the_kept_stats_are_a_recount_of_the_sessions,
    the_migration_tallies_the_sessions_stored_before,
);

/// Museum in two conditions whose sessions are abandoned after a second
/// without an answer.
fn two_conditions() -> Value {
    let mut body = museum();
    body["conditions"] = json!([
        {"name": "declared"},
        {"name": "asks_all", "options": {"strategy": "query_all"}},
    ]);
    body["abandon_after"] = json!(1);
    body
}

/// Every session of a scenario, finished or not, from its export.
async fn every_session(app: &TestApp, scenario: &str) -> Vec<Value> {
    let page = get(
        app,
        &format!("/v1/scenarios/{scenario}/sessions?status=all&limit=1000"),
    )
    .await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.text);
    (page.text.lines())
        .filter(|l| !l.is_empty())
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Asserts that scenario `id`'s stats are a recount of its sessions.
async fn assert_kept_is_recounted(app: &TestApp, id: &str, context: &str) -> Value {
    let read = scenario(app, id).await;
    let names: Vec<String> = (read["conditions"].as_array().unwrap().iter())
        .map(|c| c["name"].as_str().unwrap().to_owned())
        .collect();
    let rows = every_session(app, id).await;
    let recounted = recount::stats(&rows, &names, &candidate_ids(&read));
    let mut differences = Vec::new();
    recount::differences(&read["stats"], &recounted, "stats", &mut differences);
    assert!(
        differences.is_empty(),
        "{context}:\n{}\nkept {}\nrecounted {recounted}",
        differences.join("\n"),
        read["stats"]
    );
    read["stats"].clone()
}

/// An answer with a time drawn from the edges as well as the middle; with
/// `unsure`, now and then "not sure".
fn timed(rng: &mut ChaCha8Rng, state: &str, unsure: bool) -> Value {
    let mut body = match unsure && rng.gen_bool(0.15) {
        true => json!({"state": state, "not_sure": true}),
        false => json!({"state": state, "is_subgoal": rng.gen_bool(0.5)}),
    };
    match rng.gen_range(0..6) {
        0 => {}
        1 => body["response_ms"] = json!(0),
        2 => body["response_ms"] = json!(86_400_000),
        _ => body["response_ms"] = json!(rng.gen_range(1..20_000)),
    }
    body
}

/// Answers session `id` until it is finished or `most` answers were
/// given, now and then volunteering an answer about a candidate not asked.
async fn answer_some(
    app: &TestApp,
    rng: &mut ChaCha8Rng,
    id: &str,
    ids: &[String],
    most: usize,
    unsure: bool,
) {
    for _ in 0..most {
        let now = session(app, id).await;
        if now["status"] != "awaiting_answer" {
            return;
        }
        let asked = now["next_query"]["state"].as_str().unwrap().to_owned();
        let answered: Vec<&str> = (now["answers"].as_array().unwrap().iter())
            .map(|a| a["state"].as_str().unwrap())
            .collect();
        let volunteer = (ids.iter()).find(|c| **c != asked && !answered.contains(&c.as_str()));
        let state = match volunteer {
            Some(other) if rng.gen_bool(0.2) => other.clone(),
            _ => asked,
        };
        let body = timed(rng, &state, unsure);
        let response = post(app, &format!("/v1/sessions/{id}/answers"), &body).await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.text);
    }
}

/// Changes or withdraws one of session `id`'s answers, if it has one; a
/// session abandoned meanwhile refuses it.
async fn change_one(app: &TestApp, rng: &mut ChaCha8Rng, id: &str) {
    let now = session(app, id).await;
    let answers = now["answers"].as_array().unwrap();
    if answers.is_empty() {
        return;
    }
    let state = answers[rng.gen_range(0..answers.len())]["state"]
        .as_str()
        .unwrap()
        .to_owned();
    let path = format!("/v1/sessions/{id}/answers/{state}");
    let response = match rng.gen_range(0..3) {
        0 => call(app, Method::DELETE, &path, &[], None).await,
        _ => {
            let mut body = timed(rng, &state, true);
            body.as_object_mut().unwrap().remove("state");
            call(app, Method::PUT, &path, &[], Some(&body)).await
        }
    };
    assert!(
        [StatusCode::OK, StatusCode::CONFLICT].contains(&response.status),
        "{}",
        response.text
    );
}

/// Rounds of random joins, answers, abandonments and deletions on a
/// scenario of `app`, and with `changes` "not sure" answers and changed
/// and withdrawn ones; its id.
async fn random_rounds(app: &TestApp, seed: u64, rounds: usize, changes: bool) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (id, read) = computed_scenario(app, &two_conditions()).await;
    let ids = candidate_ids(&read);
    let mut sessions: Vec<String> = Vec::new();
    for round in 0..rounds {
        for _ in 0..rng.gen_range(3..9) {
            let started = start(app, &id).await;
            let session = id_of(&started);
            match rng.gen_range(0..4) {
                // Finished.
                0 | 1 => answer_some(app, &mut rng, &session, &ids, 100, changes).await,
                // Part answered, then left.
                2 => answer_some(app, &mut rng, &session, &ids, 1, changes).await,
                // Left at once.
                _ => {}
            }
            sessions.push(session);
        }
        for _ in 0..rng.gen_range(0..4).min(sessions.len()) * usize::from(changes) {
            let changed = sessions[rng.gen_range(0..sessions.len())].clone();
            change_one(app, &mut rng, &changed).await;
            if rng.gen_bool(0.5) {
                answer_some(app, &mut rng, &changed, &ids, 100, changes).await;
            }
        }
        for _ in 0..rng.gen_range(0..3) {
            if sessions.is_empty() {
                break;
            }
            let gone = sessions.swap_remove(rng.gen_range(0..sessions.len()));
            let response = delete(app, &format!("/v1/sessions/{gone}")).await;
            assert_eq!(response.status, StatusCode::NO_CONTENT, "{}", response.text);
        }
        assert_kept_is_recounted(app, &id, &format!("round {round}, before the wait")).await;
        // Past the time to answer: the ones left are abandoned, marked by
        // the sweep or, until it runs, counted as they are read.
        tokio::time::sleep(Duration::from_millis(1100)).await;
        if rng.gen_bool(0.5) {
            app.state.store.evict_expired().await.unwrap();
        }
        assert_kept_is_recounted(app, &id, &format!("round {round}")).await;
    }
    id
}

async fn the_kept_stats_are_a_recount_of_the_sessions(store: Store) {
    let app = spawn_app(store).await;
    let id = random_rounds(&app, 11, 4, true).await;
    let stats = assert_kept_is_recounted(&app, &id, "at the end").await;
    // The rounds reached what they were meant to.
    let conditions = stats["conditions"].as_array().unwrap();
    let total =
        |field: &str| -> i64 { conditions.iter().map(|c| c[field].as_i64().unwrap()).sum() };
    assert!(total("finished") >= 4 && total("abandoned") >= 2, "{stats}");
    assert!(
        conditions
            .iter()
            .all(|c| c["response_ms"]["median"].is_number()),
        "{stats}"
    );
}

async fn the_migration_tallies_the_sessions_stored_before(store: Store) {
    let mut app = spawn_app(store).await;
    // Without the kinds of answers the schema before them could not hold.
    let id = random_rounds(&app, 12, 2, false).await;
    let kept = assert_kept_is_recounted(&app, &id, "as kept").await;
    app.state.store.evict_expired().await.unwrap();
    let dir = app.take_dir();
    let database = app.database.clone();
    app.state.store.close().await;
    drop(app);
    // The schema as it was before the tallies: their migration runs again
    // on the rows alone.
    let version = match store {
        Store::Sqlite => 8,
        Store::Postgres => 7,
    };
    let mut undo: Vec<String> = [
        "scenario_tallies",
        "question_tallies",
        "candidate_tallies",
        "response_time_tallies",
        "response_time_buckets",
    ]
    .iter()
    .map(|table| format!("DROP TABLE {table}"))
    .collect();
    undo.push("DROP INDEX sessions_abandoning".into());
    undo.push("DROP INDEX sessions_abandoned".into());
    undo.push("ALTER TABLE sessions DROP COLUMN abandon_counted_at".into());
    undo.push(format!(
        "DELETE FROM _sqlx_migrations WHERE version = {version}"
    ));
    execute(&database, &undo).await;
    let app = reopen_app(Settings::default(), &database).await;
    let rebuilt = assert_kept_is_recounted(&app, &id, "rebuilt").await;
    assert_eq!(rebuilt, kept);
    drop(dir);
}

/// Runs `statements` on database `database`.
async fn execute(database: &str, statements: &[String]) {
    macro_rules! on {
        ($pool:ty) => {{
            let pool = <$pool>::connect(database).await.unwrap();
            for statement in statements {
                sqlx::query(statement).execute(&pool).await.unwrap();
            }
            pool.close().await;
        }};
    }
    if implicit_goals::store::is_postgres_url(database) {
        on!(sqlx::PgPool)
    } else {
        on!(sqlx::SqlitePool)
    }
}
