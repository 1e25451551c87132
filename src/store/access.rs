//! The keys that open a scenario's join or one session, by their digests,
//! and a scenario's secret: the same statements on both databases.

use super::error::StoreError;
use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Type};

use super::records::{AccessRow, ScenarioKeys};
use crate::keys;

/// Stores the digest of a key that opens `session_id` (a session, or for
/// a join key the scenario).
pub(super) async fn add_key<DB>(
    connection: &mut DB::Connection,
    digest: &str,
    kind: &str,
    session_id: &str,
    now: i64,
) -> Result<(), StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
{
    sqlx::query(
        "INSERT INTO access_keys (digest, kind, session_id, created_at) VALUES ($1, $2, $3, $4)",
    )
    .bind(digest)
    .bind(kind)
    .bind(session_id)
    .bind(now)
    .execute(&mut *connection)
    .await
    .map_err(StoreError::from)
    .map(|_| ())
}

/// What the key with `digest` opens, if it is stored.
pub(super) async fn lookup<'e, DB, E>(
    executor: E,
    digest: &str,
) -> Result<Option<AccessRow>, StoreError>
where
    DB: Database,
    E: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'r> AccessRow: FromRow<'r, DB::Row>,
{
    sqlx::query_as("SELECT kind, session_id FROM access_keys WHERE digest = $1")
        .bind(digest)
        .fetch_optional(executor)
        .await
        .map_err(StoreError::from)
}

/// A scenario's secret and join key generation; none for no scenario.
pub(super) async fn scenario_keys<'e, DB, E>(
    executor: E,
    scenario: &str,
) -> Result<Option<ScenarioKeys>, StoreError>
where
    DB: Database,
    E: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'r> ScenarioKeys: FromRow<'r, DB::Row>,
{
    sqlx::query_as(
        "SELECT secret, join_generation FROM sessions WHERE id = $1 AND kind = 'scenario'",
    )
    .bind(scenario)
    .fetch_optional(executor)
    .await
    .map_err(StoreError::from)
}

/// Moves a scenario's join key on to its next generation, inside the
/// caller's transaction: the old key opens nothing from then on. A
/// scenario stored before it had a secret is given one. None for no
/// scenario.
pub(super) async fn replace_join_key<DB>(
    connection: &mut DB::Connection,
    scenario: &str,
    now: i64,
) -> Result<Option<ScenarioKeys>, StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'r> ScenarioKeys: FromRow<'r, DB::Row>,
{
    let fresh = keys::new_secret();
    // One statement, so that two replacements at once take turns on the row.
    let moved: Option<ScenarioKeys> = sqlx::query_as(
        "UPDATE sessions SET join_generation = join_generation + 1,
                secret = COALESCE(secret, $2)
         WHERE id = $1 AND kind = 'scenario'
         RETURNING secret, join_generation",
    )
    .bind(scenario)
    .bind(fresh.as_str())
    .fetch_optional(&mut *connection)
    .await?;
    let Some(moved) = moved else {
        return Ok(None);
    };
    let secret = moved.secret.as_deref().unwrap_or(&fresh);
    sqlx::query("DELETE FROM access_keys WHERE session_id = $1 AND kind = 'join'")
        .bind(scenario)
        .execute(&mut *connection)
        .await?;
    let key = keys::join_key(secret, moved.join_generation);
    add_key::<DB>(connection, &key.digest, "join", scenario, now).await?;
    Ok(Some(moved))
}
