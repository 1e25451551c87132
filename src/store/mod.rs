//! Durable sessions: the request, the computed results, the current step
//! and an append-only answers table, in SQLite (one process, the default)
//! or PostgreSQL (any number of processes, README "Several processes"). The sessions table
//! doubles as the job queue.
//!
//! The statements both databases run alike are written once, generic over
//! sqlx's `Database` ([`tables`], the insert, the keys and joins); the two
//! backends behind one enum keep what really differs, in SQL that
//! `sqlx::Any` could not express: PostgreSQL's `FOR UPDATE SKIP LOCKED`
//! claims and leases, its one-statement answer append and `LISTEN`/`NOTIFY`;
//! SQLite's single writer with group commit and `VACUUM INTO`; and the JSON
//! aggregates that gather a session's answers.

mod access;
pub mod analysis;
mod answer_changes;
mod columns;
mod error;
mod group_commit;
pub mod idempotency;
mod joins;
pub mod migrations;
mod postgres;
mod prepared_insert;
pub mod records;
mod sqlite;
pub mod steps;
mod tables;
pub mod tallies;

use std::time::Duration;

use crate::clock::now_millis;
use crate::request::AnswerChange;
use crate::views::status::{Progress, Status};
use idempotency::IdempotencyKey;
use postgres::PgStore;
use records::{
    AccessRow, Adoption, AnswerRow, Computed, Inserted, Job, KeyKind, NewSession, PriorRow,
    Recorded, RecordedAnswer, RowKind, ScenarioKeys, SessionCounts, SessionRow, StoredSession,
    StudyRecord, StudyStatuses,
};
use sqlite::SqliteStore;

pub use error::StoreError;

/// What backs up a PostgreSQL database instead of `VACUUM INTO`.
pub const PG_BACKUP: &str = "this command copies SQLite databases; back up PostgreSQL with \
     pg_dump, for example: pg_dump --format=custom --file=implicit-goals.dump \"$DATABASE_URL\"";

/// How the store is opened.
#[derive(Debug, Clone, Copy)]
pub struct StoreOptions {
    /// How long a computation's claim holds without renewal (PostgreSQL).
    pub lease: Duration,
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

/// Runs `$call` on the store's [`tables::Tables`], whichever its database.
macro_rules! shared {
    ($store:expr, $tables:ident => $call:expr) => {
        match $store {
            Store::Sqlite(s) => {
                let $tables = &s.tables;
                $call
            }
            Store::Postgres(s) => {
                let $tables = &s.tables;
                $call
            }
        }
    };
}

impl Store {
    /// Opens (creating if missing) and migrates the database at `url`.
    pub async fn connect(url: &str, options: StoreOptions) -> Result<Store, StoreError> {
        Ok(if is_postgres_url(url) {
            Store::Postgres(PgStore::connect(url, options.lease).await?)
        } else {
            Store::Sqlite(SqliteStore::connect(url).await?)
        })
    }

    /// Whether computations are leased (and must be renewed while they run).
    pub fn leases(&self) -> bool {
        matches!(self, Store::Postgres(_))
    }

    /// Checks that the database answers.
    pub async fn ping(&self) -> Result<(), StoreError> {
        shared!(self, t => t.ping().await)
    }

    /// Stores a new queued session unless `capacity` unexpired sessions
    /// are stored already. With an idempotency key, a key seen within
    /// [`idempotency::IDEMPOTENCY_WINDOW_MS`] answers instead: its session for the same
    /// body, a refusal for another; the key and the session are stored in
    /// one transaction.
    pub async fn insert(
        &self,
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Inserted, StoreError> {
        match self {
            Store::Sqlite(s) => s.insert(new, capacity, key).await,
            Store::Postgres(s) => s.insert(new, capacity, key).await,
        }
    }

    /// A session by id with its answers in the order received (one query),
    /// unless it has expired.
    pub async fn get(&self, id: &str) -> Result<Option<(SessionRow, Vec<AnswerRow>)>, StoreError> {
        self.fetch(id, now_millis()).await
    }

    /// A session and its answers even if it has just expired: the `202`
    /// of its creation carries its body whatever its lifetime.
    pub async fn get_just_created(
        &self,
        id: &str,
    ) -> Result<Option<(SessionRow, Vec<AnswerRow>)>, StoreError> {
        self.fetch(id, i64::MIN).await
    }

    async fn fetch(
        &self,
        id: &str,
        now: i64,
    ) -> Result<Option<(SessionRow, Vec<AnswerRow>)>, StoreError> {
        let found = match self {
            Store::Sqlite(s) => s.fetch(id, now).await?,
            Store::Postgres(s) => s.fetch(id, now).await?,
        };
        found.map(StoredSession::into_parts).transpose()
    }

    /// Deletes every expired session and its answers; how many.
    pub async fn evict_expired(&self) -> Result<u64, StoreError> {
        shared!(self, t => t.evict_expired().await)
    }

    /// At start: puts the computations a stopped or killed process left
    /// behind back in the queue; how many. SQLite only: there, the lock
    /// file guarantees that no other process computes. On PostgreSQL other
    /// processes may hold live computations, so nothing is taken over: a
    /// dead process's computations come back when their leases run out.
    pub async fn requeue_interrupted(&self) -> Result<u64, StoreError> {
        match self {
            Store::Sqlite(s) => s.requeue_interrupted().await,
            Store::Postgres(_) => Ok(0),
        }
    }

    /// Claims the oldest queued session (on PostgreSQL, or one whose lease
    /// ran out), atomically.
    pub async fn claim(&self) -> Result<Option<Job>, StoreError> {
        match self {
            Store::Sqlite(s) => s.claim().await,
            Store::Postgres(s) => s.claim().await,
        }
    }

    /// Renews this process's lease on a computation, storing its progress
    /// when given; whether the lease is still this process's (false: the
    /// session was deleted, or another process took it over).
    pub async fn renew(&self, id: &str, progress: Option<Progress>) -> Result<bool, StoreError> {
        match self {
            Store::Sqlite(_) => Ok(true),
            Store::Postgres(s) => s.renew(id, progress).await,
        }
    }

    /// Puts one session back in the queue (its computation was interrupted).
    pub async fn requeue(&self, id: &str) -> Result<(), StoreError> {
        match self {
            Store::Sqlite(s) => s.requeue(id).await,
            Store::Postgres(s) => s.requeue(id).await,
        }
    }

    /// Stores a finished computation; whether it was stored (false: the
    /// computation is no longer this process's).
    pub async fn complete(&self, id: &str, computed: &Computed) -> Result<bool, StoreError> {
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
    ) -> Result<bool, StoreError> {
        match self {
            Store::Sqlite(s) => s.fail(id, reason, progress).await,
            Store::Postgres(s) => s.fail(id, reason, progress).await,
        }
    }

    /// Appends an answer at its position, or changes one, and stores the
    /// step it leads to: once this returns `Ok(Recorded::Stored)`, the
    /// answer is durable. Answers to one session are applied one at a
    /// time, across processes. New answers are group-committed; changes,
    /// which are rare, take a transaction each.
    pub async fn record_answer(&self, answer: RecordedAnswer) -> Result<Recorded, StoreError> {
        if !matches!(answer.change, AnswerChange::Add(_)) {
            return shared!(self, t => t.record_change(&answer).await);
        }
        match self {
            Store::Sqlite(s) => s.record_answer(answer).await,
            Store::Postgres(s) => s.record_answer(answer).await,
        }
    }

    /// A waiting session of a scenario takes what its scenario's
    /// computation came to; whether it was still waiting.
    pub async fn adopt(&self, id: &str, adoption: &Adoption<'_>) -> Result<bool, StoreError> {
        shared!(self, t => t.adopt(id, adoption).await)
    }

    /// Up to `limit` sessions of a scenario of `statuses` after the
    /// cursor `after` (a row's `seq`; 0 for the first page), oldest first.
    pub async fn study_sessions(
        &self,
        scenario: &str,
        statuses: StudyStatuses,
        after: i64,
        limit: i64,
    ) -> Result<Vec<StudyRecord>, StoreError> {
        match self {
            Store::Sqlite(s) => s.study_sessions(scenario, statuses, after, limit).await,
            Store::Postgres(s) => s.study_sessions(scenario, statuses, after, limit).await,
        }
    }

    /// How many rows each status has, sessions and scenarios together.
    pub async fn status_counts(&self) -> Result<Vec<(Status, i64)>, StoreError> {
        shared!(self, t => t.status_counts().await)
    }

    /// How many sessions a scenario has, and how many of them finished.
    pub async fn session_counts(&self, scenario: &str) -> Result<SessionCounts, StoreError> {
        shared!(self, t => t.session_counts(scenario).await)
    }

    /// A scenario's tallies, by condition, read in one snapshot: what its
    /// stats are made of.
    pub async fn tallies(&self, scenario: &str) -> Result<tallies::Tallies, StoreError> {
        shared!(self, t => t.tallies(scenario).await)
    }

    /// A stored version (from 1) of the learned prior of a scenario's
    /// condition; with no version, the latest (none: only the declared
    /// prior exists).
    pub async fn prior(
        &self,
        scenario: &str,
        condition: &str,
        version: Option<i64>,
    ) -> Result<Option<PriorRow>, StoreError> {
        shared!(self, t => t.prior(scenario, condition, version).await)
    }

    /// Stores a new version of the prior of a scenario's condition unless
    /// it exists (the same fit, stored by another process) or the scenario
    /// is gone; whether it was stored.
    pub async fn insert_prior(
        &self,
        scenario: &str,
        condition: &str,
        row: &PriorRow,
    ) -> Result<bool, StoreError> {
        shared!(self, t => t.insert_prior(scenario, condition, row).await)
    }

    /// Deletes a session and its answers (a scenario: with its sessions
    /// and priors) of `kind`; whether it existed.
    pub async fn delete(&self, id: &str, kind: RowKind) -> Result<bool, StoreError> {
        shared!(self, t => t.delete(id, kind).await)
    }

    /// What the key whose SHA-256 is `digest` opens, if it is stored.
    pub async fn access(&self, digest: &str) -> Result<Option<AccessRow>, StoreError> {
        shared!(self, t => t.access(digest).await)
    }

    /// Stores another key that opens an existing session (one that resumes
    /// it: the keys given before stay valid).
    pub async fn add_key(
        &self,
        digest: &str,
        kind: KeyKind,
        session: &str,
    ) -> Result<(), StoreError> {
        shared!(self, t => t.add_key(digest, kind, session).await)
    }

    /// The session `participant` joined `scenario` in, if any.
    pub async fn joined(
        &self,
        scenario: &str,
        participant: &str,
    ) -> Result<Option<String>, StoreError> {
        shared!(self, t => t.joined(scenario, participant).await)
    }

    /// Closes a scenario to joins (the ones under way when it commits are
    /// taken, none after); whether it exists.
    pub async fn close_scenario(&self, id: &str) -> Result<bool, StoreError> {
        shared!(self, t => t.close_scenario(id).await)
    }

    /// A scenario's secret and the generation of its join key; none for no
    /// scenario.
    pub async fn scenario_keys(&self, id: &str) -> Result<Option<ScenarioKeys>, StoreError> {
        shared!(self, t => t.scenario_keys(id).await)
    }

    /// Replaces a scenario's join key by the next generation's (the old one
    /// opens nothing from then on); none for no scenario.
    pub async fn replace_join_key(&self, id: &str) -> Result<Option<ScenarioKeys>, StoreError> {
        shared!(self, t => t.replace_join_key(id).await)
    }

    /// Writes a consistent copy of the database to `destination` while the
    /// service keeps running (SQLite's `VACUUM INTO`; the file must not
    /// exist). PostgreSQL has its own tool for that: `pg_dump`.
    pub async fn backup(&self, destination: &str) -> Result<(), StoreError> {
        match self {
            Store::Sqlite(s) => s.backup(destination).await,
            Store::Postgres(_) => Err(StoreError::Database(sqlx::Error::Configuration(
                PG_BACKUP.into(),
            ))),
        }
    }

    /// The changes other processes make, as they are committed: PostgreSQL
    /// only (one process on SQLite sees its own changes).
    pub async fn changes(&self) -> Result<Option<postgres::ChangeFeed>, StoreError> {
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
