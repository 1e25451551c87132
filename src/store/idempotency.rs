//! Idempotency keys: a repeat of a creation within the window gets the
//! session the key made; the same key with another body is refused. One
//! lookup for both databases.

use super::error::StoreError;
use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Type};

use super::records::Inserted;

/// How long an idempotency key is remembered: 24 hours.
pub const IDEMPOTENCY_WINDOW_MS: i64 = 24 * 3600 * 1000;

/// A request's `Idempotency-Key` with the hash of its body.
#[derive(Debug, Clone, Copy)]
pub struct IdempotencyKey<'a> {
    /// The key.
    pub key: &'a str,
    /// A hash of the body's bytes.
    pub body_hash: &'a str,
}

/// What a key seen within [`IDEMPOTENCY_WINDOW_MS`] of `now` answers
/// instead of an insert: its session for the same body (unless that one was
/// deleted or expired: then the key makes a new one), a refusal for
/// another; `None` for a new key.
pub(super) async fn known<DB>(
    connection: &mut DB::Connection,
    key: &IdempotencyKey<'_>,
    now: i64,
) -> Result<Option<Inserted>, StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'r> (String, String): FromRow<'r, DB::Row>,
    for<'r> (String,): FromRow<'r, DB::Row>,
{
    let seen: Option<(String, String)> = sqlx::query_as(
        "SELECT body_hash, session_id FROM idempotency_keys
         WHERE key = $1 AND created_at > $2",
    )
    .bind(key.key)
    .bind(now - IDEMPOTENCY_WINDOW_MS)
    .fetch_optional(&mut *connection)
    .await?;
    let Some((hash, session)) = seen else {
        return Ok(None);
    };
    if hash != key.body_hash {
        return Ok(Some(Inserted::KeyReused));
    }
    let alive: Option<(String,)> = sqlx::query_as(
        "SELECT id FROM sessions WHERE id = $1 AND (expires_at IS NULL OR expires_at > $2)",
    )
    .bind(session.as_str())
    .bind(now)
    .fetch_optional(&mut *connection)
    .await?;
    Ok(alive.map(|_| Inserted::Repeat(session)))
}
