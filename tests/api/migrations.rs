//! A database that applied an earlier wording of a migration whose comments
//! were reworded opens, keeps its sessions, and holds the current checksum
//! afterwards; any other checksum is still refused.

use axum::http::StatusCode;
use implicit_goals::settings::Settings;
use implicit_goals::store::migrations::{
    Reworded, POSTGRES, POSTGRES_REWORDED, SQLITE, SQLITE_REWORDED,
};
use implicit_goals::store::{is_postgres_url, Store as SessionStore, StoreOptions};
use implicit_goals_testkit::fixtures::museum;
use sqlx::migrate::Migrator;

use crate::harness::{on_both_stores, reopen_app, spawn_app, Store};

on_both_stores!(
    an_earlier_wording_of_a_migration_opens,
    a_changed_migration_is_still_refused,
);

fn schema(store: Store) -> (&'static Migrator, &'static [Reworded]) {
    match store {
        Store::Sqlite => (&SQLITE, SQLITE_REWORDED),
        Store::Postgres => (&POSTGRES, POSTGRES_REWORDED),
    }
}

/// Sets the checksum the database holds for `version` (when given), and
/// reads it back, on whichever database `database` names.
async fn set_checksum(database: &str, version: i64, checksum: Option<Vec<u8>>) -> Vec<u8> {
    macro_rules! on {
        ($pool:ty) => {{
            let pool = <$pool>::connect(database).await.unwrap();
            if let Some(checksum) = checksum {
                sqlx::query("UPDATE _sqlx_migrations SET checksum = $1 WHERE version = $2")
                    .bind(checksum)
                    .bind(version)
                    .execute(&pool)
                    .await
                    .unwrap();
            }
            let (held,): (Vec<u8>,) =
                sqlx::query_as("SELECT checksum FROM _sqlx_migrations WHERE version = $1")
                    .bind(version)
                    .fetch_one(&pool)
                    .await
                    .unwrap();
            pool.close().await;
            held
        }};
    }
    if is_postgres_url(database) {
        on!(sqlx::PgPool)
    } else {
        on!(sqlx::SqlitePool)
    }
}

async fn an_earlier_wording_of_a_migration_opens(store: Store) {
    let (migrator, reworded) = schema(store);
    assert!(!reworded.is_empty(), "this test needs a reworded migration");
    let mut app = spawn_app(store).await;
    let database = app.database.clone();
    let id = app.create(&museum()).await;
    let _dir = app.take_dir();
    drop(app);
    for change in reworded {
        set_checksum(
            &database,
            change.version,
            Some(change.earlier_checksum_bytes()),
        )
        .await;
    }
    let reopened = reopen_app(Settings::default(), &database).await;
    let session = reopened.get(&format!("/v1/sessions/{id}")).await;
    assert_eq!(session.status, StatusCode::OK, "{}", session.text);
    for change in reworded {
        let current = migrator
            .iter()
            .find(|m| m.version == change.version)
            .unwrap();
        let held = set_checksum(&database, change.version, None).await;
        assert_eq!(held, *current.checksum, "migration {}", change.version);
    }
}

async fn a_changed_migration_is_still_refused(store: Store) {
    let (_, reworded) = schema(store);
    let mut app = spawn_app(store).await;
    let database = app.database.clone();
    let _dir = app.take_dir();
    drop(app);
    let version = reworded[0].version;
    set_checksum(&database, version, Some(vec![7; 48])).await;
    let refused = SessionStore::connect(
        &database,
        StoreOptions {
            lease: std::time::Duration::from_secs(30),
        },
    )
    .await;
    let error = refused
        .expect_err("a checksum nobody wrote is refused")
        .to_string();
    assert!(error.contains("modified"), "{error}");
}

/// A PostgreSQL database whose answers were stored before each session's
/// row counted them gets its counts from its answers: a session answered
/// then takes its next answer at the next position, and a repeat of the
/// earlier answer is still a no-op.
#[tokio::test]
async fn answers_stored_before_the_rows_counted_them_keep_their_positions() {
    if !implicit_goals_testkit::postgres::available() {
        return;
    }
    let app = spawn_app(Store::Postgres).await;
    let database = app.database.clone();
    let id = app.create(&museum()).await;
    app.wait_computed(&id).await;
    let first = app.answer(&id, "bridge", true).await;
    assert_eq!(first.status, StatusCode::OK, "{}", first.text);
    drop(app);
    let counted = POSTGRES
        .iter()
        .find(|m| m.sql.contains("ADD COLUMN answer_count"))
        .expect("the migration that counts answers");
    let pool = sqlx::PgPool::connect(&database).await.unwrap();
    sqlx::query("ALTER TABLE sessions DROP COLUMN answer_count")
        .execute(&pool)
        .await
        .unwrap();
    sqlx::query("DELETE FROM _sqlx_migrations WHERE version = $1")
        .bind(counted.version)
        .execute(&pool)
        .await
        .unwrap();
    pool.close().await;

    let reopened = reopen_app(Settings::default(), &database).await;
    let again = reopened.answer(&id, "bridge", true).await;
    assert_eq!(again.status, StatusCode::OK, "{}", again.text);
    assert_eq!(again.json()["answers"], first.json()["answers"]);
    let next = reopened.answer(&id, "centre", false).await;
    assert_eq!(next.status, StatusCode::OK, "{}", next.text);
    let answered: Vec<&str> = (next.json()["answers"].as_array().unwrap().iter())
        .map(|a| a["state"].as_str().unwrap())
        .collect();
    assert_eq!(answered, ["bridge", "centre"]);
    assert_eq!(reopened.count_rows("answers").await, 2);
}
