//! What joins need of the store, the same statements on both databases:
//! closing a scenario to them, and the session a participant joined before.

use super::error::StoreError;
use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Type};

/// Marks scenario `id` closed at `now` (RFC 3339) unless it was already;
/// whether it exists.
pub(super) async fn close<'e, DB, E>(executor: E, id: &str, now: &str) -> Result<bool, StoreError>
where
    DB: Database,
    E: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'r> (String,): FromRow<'r, DB::Row>,
{
    // `RETURNING` says whether a row was there on both databases.
    let closed: Option<(String,)> = sqlx::query_as(
        "UPDATE sessions SET closed_at = COALESCE(closed_at, $2)
         WHERE id = $1 AND kind = 'scenario' RETURNING id",
    )
    .bind(id)
    .bind(now)
    .fetch_optional(executor)
    .await?;
    Ok(closed.is_some())
}

/// The session participant `participant` joined scenario `scenario` in, if
/// any (by the unique index of both).
pub(super) async fn joined<'e, DB, E>(
    executor: E,
    scenario: &str,
    participant: &str,
) -> Result<Option<String>, StoreError>
where
    DB: Database,
    E: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'r> (String,): FromRow<'r, DB::Row>,
{
    let found: Option<(String,)> =
        sqlx::query_as("SELECT id FROM sessions WHERE scenario_id = $1 AND participant = $2")
            .bind(scenario)
            .bind(participant)
            .fetch_optional(executor)
            .await?;
    Ok(found.map(|(id,)| id))
}
