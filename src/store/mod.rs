//! Durable sessions: the request, the computed results, the current step
//! and an append-only answers table, in SQLite (one process, the default)
//! or PostgreSQL (any number of processes, README "Several processes"). The sessions table
//! doubles as the job queue.
//!
//! Two implementations behind one enum rather than one over `sqlx::Any`:
//! the guarantees differ in SQL that `Any` cannot express (PostgreSQL's
//! `FOR UPDATE SKIP LOCKED`, row locks, `LISTEN`/`NOTIFY`, `json` columns;
//! SQLite's single writer with group commit, `VACUUM INTO`), and `Any`
//! decodes neither JSON nor our status type.

mod postgres;
mod sqlite;

use std::time::Duration;

use sqlx::types::Json;
use sqlx::FromRow;

use crate::session::{Progress, ResultsView, Status, StepView};

pub use postgres::PgStore;
pub use sqlite::SqliteStore;

/// A stored session.
#[derive(Debug, Clone, FromRow)]
pub struct SessionRow {
    /// Public id.
    pub id: String,
    /// RFC 3339.
    pub created_at: String,
    /// Status.
    pub status: Status,
    /// The request body as received.
    pub request: String,
    /// The options echo.
    pub options: Json<serde_json::Value>,
    /// Warnings, in words.
    pub warnings: Json<Vec<String>>,
    /// Last stored progress (rows may hold a JSON `null`).
    pub progress: Option<Json<Option<Progress>>>,
    /// The planner's analysis, in [`crate::stored`]'s format.
    pub analysis: Option<String>,
    /// The results view.
    pub results: Option<Json<ResultsView>>,
    /// The step view.
    pub step: Option<Json<StepView>>,
    /// Why it failed.
    pub failure: Option<String>,
    /// When it expires, in milliseconds since the Unix epoch (none: never).
    pub expires_at: Option<i64>,
}

impl SessionRow {
    /// The last stored progress.
    pub fn stored_progress(&self) -> Option<Progress> {
        self.progress.as_ref().and_then(|p| p.0)
    }
}

/// A session row with its answers as a JSON array of `[state, bool]`.
#[derive(FromRow)]
struct StoredSession {
    #[sqlx(flatten)]
    row: SessionRow,
    answers: String,
}

impl StoredSession {
    fn into_parts(self) -> Result<(SessionRow, Vec<AnswerRow>), sqlx::Error> {
        let answers: Vec<(String, bool)> =
            serde_json::from_str(&self.answers).map_err(|e| sqlx::Error::Decode(Box::new(e)))?;
        let answers = answers
            .into_iter()
            .map(|(state, is_subgoal)| AnswerRow { state, is_subgoal })
            .collect();
        Ok((self.row, answers))
    }
}

/// A stored answer.
#[derive(Debug, Clone, FromRow)]
pub struct AnswerRow {
    /// Candidate id.
    pub state: String,
    /// The answer.
    pub is_subgoal: bool,
}

/// A claimed job.
#[derive(Debug, Clone, FromRow)]
pub struct Job {
    /// Session id.
    pub id: String,
    /// The request body.
    pub request: String,
}

/// What a finished computation stores.
#[derive(Debug, Clone)]
pub struct Computed {
    /// `awaiting_answer` or `finished`.
    pub status: Status,
    /// Final progress.
    pub progress: Option<Progress>,
    /// Analysis, in [`crate::stored`]'s format.
    pub analysis: String,
    /// Results view.
    pub results: ResultsView,
    /// Step view.
    pub step: StepView,
    /// Warnings, in words.
    pub warnings: Vec<String>,
}

/// A session to store.
#[derive(Debug, Clone)]
pub struct NewSession<'a> {
    /// Public id.
    pub id: &'a str,
    /// RFC 3339.
    pub created_at: &'a str,
    /// The request body as received.
    pub request: &'a str,
    /// The options echo.
    pub options: &'a serde_json::Value,
    /// Validation warnings, in words.
    pub warnings: &'a [String],
    /// Milliseconds since the Unix epoch; none: never expires.
    pub expires_at: Option<i64>,
}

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

/// What [`Store::insert`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Inserted {
    /// Stored the new session.
    New,
    /// The key was used for this session with the same body.
    Repeat(String),
    /// The key was used with another body.
    KeyReused,
    /// The store holds its maximum of sessions.
    Full,
}

/// An answer to store with the step it leads to.
#[derive(Debug, Clone)]
pub struct RecordedAnswer {
    /// The session.
    pub session: String,
    /// Its place among the session's answers.
    pub position: usize,
    /// Candidate id.
    pub state: String,
    /// The answer.
    pub is_subgoal: bool,
    /// The session's status after it.
    pub status: Status,
    /// The step view after it.
    pub step: StepView,
    /// The analysis, when taking the step changed it.
    pub analysis: Option<String>,
    /// All of the session's warnings, when taking the step added one.
    pub warnings: Option<Vec<String>>,
    /// The session's new expiry.
    pub expires_at: Option<i64>,
}

/// What [`Store::record_answer`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recorded {
    /// The answer is durable.
    Stored,
    /// Another process answered the session since it was read: nothing was
    /// stored; read it again and decide again.
    Stale,
    /// The session was deleted since it was read.
    Gone,
}

/// A change announced by another process (or this one) through the
/// database.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Change {
    /// A session was queued (created or given back).
    Queued(String),
    /// A stored session changed (or was deleted).
    Changed(String),
    /// The feed was interrupted: any session may have changed meanwhile.
    Missed,
}

/// Milliseconds since the Unix epoch, now.
pub fn now_millis() -> i64 {
    (time::OffsetDateTime::now_utc().unix_timestamp_nanos() / 1_000_000) as i64
}

/// Whether an error is a moment's unavailability of the database (no
/// connection in time, a dropped connection, a server shutting down or
/// starting, a conflict to retry) rather than a fault.
pub fn is_transient(error: &sqlx::Error) -> bool {
    match error {
        sqlx::Error::PoolTimedOut
        | sqlx::Error::PoolClosed
        | sqlx::Error::Io(_)
        | sqlx::Error::WorkerCrashed => true,
        sqlx::Error::Database(e) => e.code().is_some_and(|code| {
            // PostgreSQL's SQLSTATE: connection exceptions (class 08),
            // admin/crash shutdown and "cannot connect now" (57P01..03),
            // too many connections, serialization failures and deadlocks.
            code.starts_with("08")
                || matches!(
                    &*code,
                    "57P01" | "57P02" | "57P03" | "53300" | "40001" | "40P01"
                )
        }),
        _ => false,
    }
}

/// What backs up a PostgreSQL database instead of `VACUUM INTO`.
pub const PG_BACKUP: &str = "this command copies SQLite databases; back up PostgreSQL with \
     pg_dump, for example: pg_dump --format=custom --file=implicit-goals.dump \"$DATABASE_URL\"";

/// How the store is opened.
#[derive(Debug, Clone, Copy)]
pub struct StoreOptions {
    /// How long a computation's claim holds without renewal (PostgreSQL).
    pub lease: Duration,
}

impl Default for StoreOptions {
    fn default() -> Self {
        StoreOptions {
            lease: Duration::from_secs(30),
        }
    }
}

/// The session store, on one of its two databases.
#[derive(Debug, Clone)]
pub enum Store {
    /// One process on a file.
    Sqlite(SqliteStore),
    /// Any number of processes on one server.
    Postgres(PgStore),
}

/// Whether `url` names a PostgreSQL database.
pub fn is_postgres_url(url: &str) -> bool {
    url.starts_with("postgres://") || url.starts_with("postgresql://")
}

impl Store {
    /// Opens (creating if missing) and migrates the database at `url`.
    pub async fn connect(url: &str, options: StoreOptions) -> Result<Store, sqlx::Error> {
        Ok(if is_postgres_url(url) {
            Store::Postgres(PgStore::connect(url, options).await?)
        } else {
            Store::Sqlite(SqliteStore::connect(url).await?)
        })
    }

    /// Whether computations are leased (and must be renewed while they run).
    pub fn leases(&self) -> bool {
        matches!(self, Store::Postgres(_))
    }

    /// Checks that the database answers.
    pub async fn ping(&self) -> Result<(), sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.ping().await,
            Store::Postgres(s) => s.ping().await,
        }
    }

    /// Stores a new queued session unless `capacity` unexpired sessions
    /// are stored already. With an idempotency key, a key seen within
    /// [`IDEMPOTENCY_WINDOW_MS`] answers instead: its session for the same
    /// body, a refusal for another; the key and the session are stored in
    /// one transaction.
    pub async fn insert(
        &self,
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Inserted, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.insert(new, capacity, key).await,
            Store::Postgres(s) => s.insert(new, capacity, key).await,
        }
    }

    /// A session by id with its answers in the order received (one query),
    /// unless it has expired.
    pub async fn get(&self, id: &str) -> Result<Option<(SessionRow, Vec<AnswerRow>)>, sqlx::Error> {
        self.fetch(id, now_millis()).await
    }

    /// A session and its answers even if it has just expired: the `202`
    /// of its creation carries its body whatever its lifetime.
    pub async fn get_just_created(
        &self,
        id: &str,
    ) -> Result<Option<(SessionRow, Vec<AnswerRow>)>, sqlx::Error> {
        self.fetch(id, i64::MIN).await
    }

    async fn fetch(
        &self,
        id: &str,
        now: i64,
    ) -> Result<Option<(SessionRow, Vec<AnswerRow>)>, sqlx::Error> {
        let found = match self {
            Store::Sqlite(s) => s.fetch(id, now).await?,
            Store::Postgres(s) => s.fetch(id, now).await?,
        };
        found.map(StoredSession::into_parts).transpose()
    }

    /// Deletes every expired session and its answers; how many.
    pub async fn evict_expired(&self) -> Result<u64, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.evict_expired().await,
            Store::Postgres(s) => s.evict_expired().await,
        }
    }

    /// At start: puts the computations a stopped or killed process left
    /// behind back in the queue; how many. SQLite only: there, the lock
    /// file guarantees that no other process computes. On PostgreSQL other
    /// processes may hold live computations, so nothing is taken over: a
    /// dead process's computations come back when their leases run out.
    pub async fn requeue_interrupted(&self) -> Result<u64, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.requeue_interrupted().await,
            Store::Postgres(_) => Ok(0),
        }
    }

    /// Claims the oldest queued session (on PostgreSQL, or one whose lease
    /// ran out), atomically.
    pub async fn claim(&self) -> Result<Option<Job>, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.claim().await,
            Store::Postgres(s) => s.claim().await,
        }
    }

    /// Renews this process's lease on a computation, storing its progress
    /// when given; whether the lease is still this process's (false: the
    /// session was deleted, or another process took it over).
    pub async fn renew(&self, id: &str, progress: Option<Progress>) -> Result<bool, sqlx::Error> {
        match self {
            Store::Sqlite(_) => Ok(true),
            Store::Postgres(s) => s.renew(id, progress).await,
        }
    }

    /// Puts one session back in the queue (its computation was interrupted).
    pub async fn requeue(&self, id: &str) -> Result<(), sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.requeue(id).await,
            Store::Postgres(s) => s.requeue(id).await,
        }
    }

    /// Stores a finished computation; whether it was stored (false: the
    /// computation is no longer this process's).
    pub async fn complete(&self, id: &str, computed: &Computed) -> Result<bool, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.complete(id, computed).await,
            Store::Postgres(s) => s.complete(id, computed).await,
        }
    }

    /// Marks a computation failed; whether it was stored.
    pub async fn fail(
        &self,
        id: &str,
        reason: &str,
        progress: Option<Progress>,
    ) -> Result<bool, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.fail(id, reason, progress).await,
            Store::Postgres(s) => s.fail(id, reason, progress).await,
        }
    }

    /// Appends an answer at its position and stores the step it leads to:
    /// once this returns `Ok(Recorded::Stored)`, the answer is durable.
    /// Answers to one session are applied one at a time, across processes.
    pub async fn record_answer(&self, answer: RecordedAnswer) -> Result<Recorded, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.record_answer(answer).await.map(|()| Recorded::Stored),
            Store::Postgres(s) => s.record_answer(&answer).await,
        }
    }

    /// Deletes a session and its answers; whether it existed.
    pub async fn delete(&self, id: &str) -> Result<bool, sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.delete(id).await,
            Store::Postgres(s) => s.delete(id).await,
        }
    }

    /// Writes a consistent copy of the database to `destination` while the
    /// service keeps running (SQLite's `VACUUM INTO`; the file must not
    /// exist). PostgreSQL has its own tool for that: `pg_dump`.
    pub async fn backup(&self, destination: &str) -> Result<(), sqlx::Error> {
        match self {
            Store::Sqlite(s) => s.backup(destination).await,
            Store::Postgres(_) => Err(sqlx::Error::Configuration(PG_BACKUP.into())),
        }
    }

    /// The changes other processes make, as they are committed: PostgreSQL
    /// only (one process on SQLite sees its own changes).
    pub async fn changes(&self) -> Result<Option<postgres::ChangeFeed>, sqlx::Error> {
        match self {
            Store::Sqlite(_) => Ok(None),
            Store::Postgres(s) => s.changes().await.map(Some),
        }
    }

    /// Closes the pool.
    pub async fn close(&self) {
        match self {
            Store::Sqlite(s) => s.close().await,
            Store::Postgres(s) => s.close().await,
        }
    }
}

/// Status is stored as its name (text) in both databases.
impl<DB: sqlx::Database> sqlx::Type<DB> for Status
where
    str: sqlx::Type<DB>,
{
    fn type_info() -> DB::TypeInfo {
        <str as sqlx::Type<DB>>::type_info()
    }

    fn compatible(ty: &DB::TypeInfo) -> bool {
        <str as sqlx::Type<DB>>::compatible(ty)
    }
}

impl<'q, DB: sqlx::Database> sqlx::Encode<'q, DB> for Status
where
    &'q str: sqlx::Encode<'q, DB>,
{
    fn encode_by_ref(
        &self,
        buf: &mut <DB as sqlx::Database>::ArgumentBuffer<'q>,
    ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
        <&str as sqlx::Encode<'q, DB>>::encode(self.as_str(), buf)
    }
}

impl<'r, DB: sqlx::Database> sqlx::Decode<'r, DB> for Status
where
    &'r str: sqlx::Decode<'r, DB>,
{
    fn decode(
        value: <DB as sqlx::Database>::ValueRef<'r>,
    ) -> Result<Self, sqlx::error::BoxDynError> {
        let name = <&str as sqlx::Decode<'r, DB>>::decode(value)?;
        Status::from_name(name).ok_or_else(|| format!("unknown session status {name:?}").into())
    }
}
