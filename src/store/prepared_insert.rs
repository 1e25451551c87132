//! A new session as a store's insert queue holds it: owned, its JSON
//! already encoded, so that it can wait for the next group commit; and its
//! insert, one for both databases.

use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Type};

use super::columns::JsonText;
use super::idempotency::{self, IdempotencyKey};
use super::records::{Inserted, NewSession, RowKind};
use crate::clock::now_millis;
use crate::views::status::Status;

/// A session to insert, owned and encoded, so that it can wait in a
/// store's insert queue.
#[derive(Debug)]
pub(super) struct PreparedInsert {
    pub(super) id: String,
    pub(super) created_at: String,
    pub(super) status: Status,
    pub(super) request: String,
    pub(super) options: String,
    pub(super) warnings: String,
    pub(super) expires_at: Option<i64>,
    pub(super) kind: RowKind,
    pub(super) name: Option<String>,
    pub(super) scenario_id: Option<String>,
    pub(super) prior_version: Option<i64>,
    pub(super) step: Option<String>,
    pub(super) finished_at: Option<String>,
    pub(super) progress: Option<String>,
    pub(super) participant: Option<String>,
    pub(super) attributes: Option<String>,
    pub(super) consented_at: Option<String>,
    pub(super) secret: Option<String>,
    pub(super) abandon_after: Option<i64>,
    pub(super) abandons_at: Option<i64>,
    pub(super) max_sessions: Option<i64>,
    /// The digest of the key that opens it, and the key's kind.
    pub(super) key_digest: Option<(String, &'static str)>,
    pub(super) capacity: i64,
    /// The idempotency key and the body's hash.
    pub(super) key: Option<(String, String)>,
    /// When it was asked for, in milliseconds since the Unix epoch.
    pub(super) now: i64,
}

/// A value's JSON text, to bind to a JSON column.
pub(super) fn json_text<T: serde::Serialize + ?Sized>(value: &T) -> Result<String, sqlx::Error> {
    serde_json::to_string(value).map_err(|e| sqlx::Error::Encode(Box::new(e)))
}

impl PreparedInsert {
    pub(super) fn of(
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Self, sqlx::Error> {
        let start = new.of_scenario.as_ref().and_then(|o| o.start.as_ref());
        Ok(PreparedInsert {
            id: new.id.to_owned(),
            created_at: new.created_at.to_owned(),
            status: start.map_or(Status::Queued, |s| s.status),
            request: new.request.to_owned(),
            options: json_text(new.options)?,
            warnings: json_text(new.warnings)?,
            expires_at: new.expires_at,
            kind: new.kind,
            name: new.name.map(str::to_owned),
            scenario_id: new.of_scenario.as_ref().map(|o| o.scenario_id.to_owned()),
            prior_version: start.map(|s| s.prior_version),
            step: start.map(|s| json_text(s.step)).transpose()?,
            finished_at: start
                .filter(|s| s.status == Status::Finished)
                .map(|_| new.created_at.to_owned()),
            progress: start
                .and_then(|s| s.progress)
                .map(|p| json_text(&p))
                .transpose()?,
            participant: new.joined.participant.map(str::to_owned),
            attributes: new.joined.attributes.map(json_text).transpose()?,
            consented_at: new.joined.consented_at.map(str::to_owned),
            secret: new.secret.map(str::to_owned),
            abandon_after: new.joined.abandon_after,
            abandons_at: (new.joined.abandon_after).map(|after| now_millis().saturating_add(after)),
            max_sessions: new.joined.max_sessions,
            key_digest: new.key.map(|k| (k.digest.to_owned(), k.kind.as_str())),
            capacity: i64::try_from(capacity).unwrap_or(i64::MAX),
            key: key.map(|k| (k.key.to_owned(), k.body_hash.to_owned())),
            now: now_millis(),
        })
    }
}

/// A session's insert: stored unless `capacity` unexpired sessions are
/// (the row count answers first, so that a store far from full counts
/// nothing).
const INSERT_SESSION: &str =
    "INSERT INTO sessions (id, created_at, updated_at, status, request, options, warnings,
                          expires_at, kind, name, scenario_id, prior_version,
                          step, finished_at, progress, participant, attributes,
                          consented_at, secret, abandon_after, abandons_at)
    SELECT $1, $2, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $16, $17, $18,
           $19, $20, $21, $22
    WHERE CASE WHEN (SELECT n FROM row_counts WHERE name = 'sessions') < $15 THEN TRUE
               ELSE (SELECT COUNT(*) FROM sessions
                     WHERE expires_at IS NULL OR expires_at > $14) < $15 END
    RETURNING id";

/// Remembers an idempotency key for its window.
const REMEMBER_KEY: &str = "INSERT INTO idempotency_keys (key, body_hash, session_id, created_at)
    VALUES ($1, $2, $3, $4)
    ON CONFLICT (key) DO UPDATE
    SET body_hash = excluded.body_hash, session_id = excluded.session_id,
        created_at = excluded.created_at";

/// Inserts one prepared session on `connection`, inside the transaction of
/// a batch of inserts (which, on PostgreSQL, holds the creation lock):
/// what the store's insert answers for it.
pub(super) async fn insert_row<DB>(
    connection: &mut DB::Connection,
    row: &PreparedInsert,
) -> Result<Inserted, sqlx::Error>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> Option<&'q str>: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'q> Option<i64>: Encode<'q, DB> + Type<DB>,
    for<'q> JsonText<'q>: Encode<'q, DB> + Type<DB>,
    for<'q> Option<JsonText<'q>>: Encode<'q, DB> + Type<DB>,
    for<'q> RowKind: Encode<'q, DB> + Type<DB>,
    for<'r> (String, String): FromRow<'r, DB::Row>,
    for<'r> (String,): FromRow<'r, DB::Row>,
    for<'r> (Option<String>,): FromRow<'r, DB::Row>,
    for<'r> (i64,): FromRow<'r, DB::Row>,
{
    if let Some((key, body_hash)) = &row.key {
        let key = IdempotencyKey { key, body_hash };
        if let Some(known) = idempotency::known::<DB>(&mut *connection, &key, row.now).await? {
            return Ok(known);
        }
    }
    if let (Some(scenario), Some(participant)) = (&row.scenario_id, &row.participant) {
        // The batch holds the creation lock (PostgreSQL) or the one writer
        // (SQLite), and the unique index backs this up.
        if let Some(id) =
            super::joins::joined::<DB, _>(&mut *connection, scenario, participant).await?
        {
            return Ok(Inserted::Rejoined(id));
        }
    }
    if let Some(scenario) = &row.scenario_id {
        if let Some(refused) = refusal::<DB>(&mut *connection, scenario, row.max_sessions).await? {
            return Ok(refused);
        }
    }
    let stored: Option<(String,)> = sqlx::query_as(INSERT_SESSION)
        .bind(row.id.as_str())
        .bind(row.created_at.as_str())
        .bind(row.status.as_str())
        .bind(row.request.as_str())
        .bind(JsonText(&row.options))
        .bind(JsonText(&row.warnings))
        .bind(row.expires_at)
        .bind(row.kind)
        .bind(row.name.as_deref())
        .bind(row.scenario_id.as_deref())
        .bind(row.prior_version)
        .bind(row.step.as_deref().map(JsonText))
        .bind(row.finished_at.as_deref())
        .bind(row.now)
        .bind(row.capacity)
        .bind(row.progress.as_deref().map(JsonText))
        .bind(row.participant.as_deref())
        .bind(row.attributes.as_deref())
        .bind(row.consented_at.as_deref())
        .bind(row.secret.as_deref())
        .bind(row.abandon_after)
        .bind(row.abandons_at)
        .fetch_optional(&mut *connection)
        .await?;
    if stored.is_none() {
        return Ok(Inserted::Full);
    }
    if let Some((digest, kind)) = &row.key_digest {
        super::access::add_key::<DB>(&mut *connection, digest, kind, &row.id, row.now).await?;
    }
    if let Some((key, body_hash)) = &row.key {
        sqlx::query(REMEMBER_KEY)
            .bind(key.as_str())
            .bind(body_hash.as_str())
            .bind(row.id.as_str())
            .bind(row.now)
            .execute(&mut *connection)
            .await?;
    }
    Ok(Inserted::New)
}

/// Why a join to `scenario` is refused, inside the batch's transaction
/// (which holds the creation lock on PostgreSQL, the one writer on SQLite):
/// the scenario was closed, or holds `max_sessions` sessions already.
async fn refusal<DB>(
    connection: &mut DB::Connection,
    scenario: &str,
    max_sessions: Option<i64>,
) -> Result<Option<Inserted>, sqlx::Error>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'r> (Option<String>,): FromRow<'r, DB::Row>,
    for<'r> (i64,): FromRow<'r, DB::Row>,
{
    let closed: Option<(Option<String>,)> =
        sqlx::query_as("SELECT closed_at FROM sessions WHERE id = $1")
            .bind(scenario)
            .fetch_optional(&mut *connection)
            .await?;
    if closed.is_some_and(|(at,)| at.is_some()) {
        return Ok(Some(Inserted::Closed));
    }
    let Some(max) = max_sessions else {
        return Ok(None);
    };
    let (count,): (i64,) = sqlx::query_as("SELECT COUNT(*) FROM sessions WHERE scenario_id = $1")
        .bind(scenario)
        .fetch_one(&mut *connection)
        .await?;
    Ok((count >= max).then_some(Inserted::ScenarioFull))
}
