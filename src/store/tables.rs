//! The statements both databases run alike, written once over sqlx's
//! `Database`. The backends keep only what really differs: claims and
//! leases, the answer append, the reads that gather a session's answers
//! (each database has its own JSON aggregate), the change feed and backups.

use super::error::{retrying_conflicts, StoreError};
use std::sync::Arc;

use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Pool, Type};
use tokio::sync::{Mutex, MutexGuard};

use super::access;
use super::answer_changes::{self, ChangedSession};
use super::columns::{JsonText, RowsAffected};
use super::idempotency::{self, IdempotencyKey, IDEMPOTENCY_WINDOW_MS};
use super::joins;
use super::prepared_insert::{json_text, PreparedInsert, PreparedStart};
use super::records::{
    AccessRow, Adoption, Assignment, Inserted, KeyKind, PriorRow, Recorded, RecordedAnswer,
    RowKind, ScenarioKeys, SessionCounts, TallyKey,
};
use super::tallies::{self, CandidateTally, ConditionTally, DeletedRow, QuestionTally, Tallies};
use crate::clock::{now_millis, now_rfc3339};
use crate::conditions::DEFAULT_CONDITION;
use crate::views::status::Status;

/// A session's insert: stored unless `capacity` unexpired sessions are
/// (the row count answers first, so that a store far from full counts
/// nothing).
const INSERT_SESSION: &str =
    "INSERT INTO sessions (id, created_at, updated_at, status, request, options, warnings,
                          expires_at, kind, name, scenario_id, prior_version,
                          step, finished_at, progress, participant, attributes,
                          consented_at, secret, abandon_after, abandons_at, condition)
    SELECT $1, $2, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $16, $17, $18,
           $19, $20, $21, $22, $23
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

/// Where a join goes in its scenario's assignment.
enum Place {
    /// Its scenario has one condition.
    Only,
    /// The next place of the permuted blocks.
    Next { condition: usize },
    /// The place of an abandoned session, in its condition.
    Replacing { session: String, condition: usize },
}

impl Place {
    fn condition(&self) -> usize {
        match self {
            Place::Only => 0,
            Place::Next { condition } | Place::Replacing { condition, .. } => *condition,
        }
    }
}

/// The shared statements on one database's pool.
pub(super) struct Tables<DB: Database> {
    pool: Pool<DB>,
    /// SQLite's one writer: every write waits here, a queue, rather than
    /// in SQLite's busy handler, which sleeps and retries. None on
    /// PostgreSQL, whose row locks order writes.
    writes: Option<Arc<Mutex<()>>>,
    /// The statements whose text differs between the databases.
    statements: Dialect,
}

/// The few statements whose text differs between the databases.
#[derive(Debug, Clone, Copy)]
pub(super) struct Dialect {
    /// What a batch of new sessions runs first in its transaction:
    /// PostgreSQL's creation lock, so that the capacity check and the
    /// idempotency keys hold across processes.
    pub(super) creation_lock: Option<&'static str>,
    /// Reads what a session about to be deleted had tallied (`$1` its id,
    /// `$2` its kind), locking its row where rows lock, so that a finish
    /// committing meanwhile is either seen or refused.
    pub(super) deleted_row: &'static str,
    /// What a read of several statements runs first to see one snapshot
    /// (SQLite's transactions do already).
    pub(super) read_snapshot: Option<&'static str>,
    /// Locks a scenario's tallies (`$1`) before a batch of joins touches
    /// anything else, so that a transaction holding them (a deletion) never
    /// waits for the batch while the batch waits for them.
    pub(super) lock_tallies: Option<&'static str>,
    /// Reads the session whose answer changes (`$1`), locking its row where
    /// rows lock.
    pub(super) changed_row: &'static str,
}

const CHANGED_ROW: &str =
    "SELECT status, step, abandon_counted_at, answer_count, updated_at, scenario_id
     FROM sessions WHERE id = $1 AND kind = 'session'";

const DELETED_ROW: &str = "SELECT scenario_id, condition, status, step, abandon_counted_at
     FROM sessions WHERE id = $1 AND kind = $2";

/// SQLite's: its one writer orders every write.
pub(super) const SQLITE_DIALECT: Dialect = Dialect {
    creation_lock: None,
    deleted_row: DELETED_ROW,
    read_snapshot: None,
    lock_tallies: None,
    changed_row: CHANGED_ROW,
};

/// PostgreSQL's.
pub(super) const POSTGRES_DIALECT: Dialect = Dialect {
    // The advisory lock 0x1d5e5510.
    creation_lock: Some("SELECT pg_advisory_xact_lock(492721424)"),
    deleted_row: "SELECT scenario_id, condition, status, step, abandon_counted_at
         FROM sessions WHERE id = $1 AND kind = $2 FOR UPDATE",
    read_snapshot: Some("SET TRANSACTION ISOLATION LEVEL REPEATABLE READ, READ ONLY"),
    lock_tallies: Some(
        "SELECT condition FROM scenario_tallies WHERE scenario_id = $1 ORDER BY condition FOR UPDATE",
    ),
    changed_row: "SELECT status, step, abandon_counted_at, answer_count, updated_at, scenario_id
         FROM sessions WHERE id = $1 AND kind = 'session' FOR UPDATE",
};

impl<DB: Database> Clone for Tables<DB> {
    fn clone(&self) -> Self {
        Tables {
            pool: self.pool.clone(),
            writes: self.writes.clone(),
            statements: self.statements,
        }
    }
}

impl<DB: Database> std::fmt::Debug for Tables<DB> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tables").finish_non_exhaustive()
    }
}

impl<DB> Tables<DB>
where
    DB: Database,
    for<'c> &'c mut DB::Connection: Executor<'c, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> Option<&'q str>: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'q> Option<i64>: Encode<'q, DB> + Type<DB>,
    for<'q> JsonText<'q>: Encode<'q, DB> + Type<DB>,
    for<'q> Option<JsonText<'q>>: Encode<'q, DB> + Type<DB>,
    DB::QueryResult: RowsAffected,
    for<'q> Status: Encode<'q, DB> + Type<DB>,
    for<'q> RowKind: Encode<'q, DB> + Type<DB>,
    for<'r> (String,): FromRow<'r, DB::Row>,
    for<'r> (String, String): FromRow<'r, DB::Row>,
    for<'r> (String, Option<String>): FromRow<'r, DB::Row>,
    for<'r> (Option<String>,): FromRow<'r, DB::Row>,
    for<'r> (i64,): FromRow<'r, DB::Row>,
    for<'r> (Status, i64): FromRow<'r, DB::Row>,
    for<'r> SessionCounts: FromRow<'r, DB::Row>,
    for<'r> PriorRow: FromRow<'r, DB::Row>,
    for<'r> AccessRow: FromRow<'r, DB::Row>,
    for<'r> ScenarioKeys: FromRow<'r, DB::Row>,
    for<'r> DeletedRow: FromRow<'r, DB::Row>,
    for<'r> ConditionTally: FromRow<'r, DB::Row>,
    for<'r> CandidateTally: FromRow<'r, DB::Row>,
    for<'r> QuestionTally: FromRow<'r, DB::Row>,
    for<'r> (String, i64): FromRow<'r, DB::Row>,
    for<'r> (i64, i64): FromRow<'r, DB::Row>,
    for<'q> bool: Encode<'q, DB> + Type<DB>,
    for<'q> Option<bool>: Encode<'q, DB> + Type<DB>,
    for<'r> ChangedSession: FromRow<'r, DB::Row>,
    for<'r> (Option<bool>, Option<String>): FromRow<'r, DB::Row>,
{
    /// The statements on `pool`, in `statements`' dialect; `writes` is
    /// SQLite's one writer.
    pub(super) fn new(pool: Pool<DB>, writes: Option<Arc<Mutex<()>>>, statements: Dialect) -> Self {
        Tables {
            pool,
            writes,
            statements,
        }
    }

    /// Waits for the turn to write, where the database takes one writer.
    async fn writing(&self) -> Option<MutexGuard<'_, ()>> {
        match &self.writes {
            Some(writes) => Some(writes.lock().await),
            None => None,
        }
    }

    /// Checks that the database answers.
    pub(super) async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1")
            .execute(&self.pool)
            .await
            .map_err(StoreError::from)
            .map(|_| ())
    }

    /// Stores a batch of new sessions in one transaction, each checked in
    /// turn ([`Tables::insert_row`]): what each insert did.
    pub(super) async fn insert_rows(
        &self,
        rows: &[Arc<PreparedInsert>],
    ) -> Result<Vec<Inserted>, StoreError> {
        let mut tx = self.pool.begin().await?;
        if let Some(lock) = self.statements.creation_lock {
            sqlx::query(lock).execute(&mut *tx).await?;
        }
        if let Some(lock) = self.statements.lock_tallies {
            let mut scenarios: Vec<&str> = (rows.iter())
                .filter_map(|r| r.scenario_id.as_deref())
                .collect();
            scenarios.sort_unstable();
            scenarios.dedup();
            for scenario in scenarios {
                sqlx::query(lock).bind(scenario).execute(&mut *tx).await?;
            }
        }
        let mut results = Vec::with_capacity(rows.len());
        let mut joined = Vec::new();
        for row in rows {
            results.push(Self::insert_row(&mut tx, row, &mut joined).await?);
        }
        // In the order of their tallies' rows, as every transaction takes
        // them: two batches of two conditions do not wait on each other in
        // a cycle.
        joined.sort();
        for (key, session, finished) in &joined {
            tallies::count_join::<DB>(&mut tx, &key.scenario, &key.condition).await?;
            if let Some(kind) = finished {
                tallies::count_finish::<DB>(&mut tx, session, 1, kind).await?;
            }
        }
        tx.commit().await?;
        Ok(results)
    }

    /// Deletes every expired session and its answers, and the idempotency
    /// keys past their window; how many sessions.
    pub(super) async fn evict_expired(&self) -> Result<u64, StoreError> {
        let _writing = self.writing().await;
        let now = now_millis();
        sqlx::query("DELETE FROM idempotency_keys WHERE created_at <= $1")
            .bind(now - IDEMPOTENCY_WINDOW_MS)
            .execute(&self.pool)
            .await?;
        retrying_conflicts(|| self.mark_abandoned(now)).await?;
        // Sessions of scenarios never expire; a scenario expires only at
        // the time it set, and takes its sessions with it.
        sqlx::query("DELETE FROM sessions WHERE expires_at <= $1")
            .bind(now)
            .execute(&self.pool)
            .await
            .map_err(StoreError::from)
            .map(|r| r.rows_affected())
    }

    /// Tallies as abandoned the sessions past their time to answer at
    /// `now`, marking each as counted, in one transaction.
    async fn mark_abandoned(&self, now: i64) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        let marked: Vec<(String, Option<String>)> = sqlx::query_as(
            "UPDATE sessions SET abandon_counted_at = $1
             WHERE status = 'awaiting_answer' AND abandons_at <= $1
               AND abandon_counted_at IS NULL AND scenario_id IS NOT NULL
             RETURNING scenario_id, condition",
        )
        .bind(now)
        .fetch_all(&mut *tx)
        .await?;
        let mut counts: std::collections::BTreeMap<(String, String), i64> = Default::default();
        for (scenario, condition) in marked {
            let condition = condition.unwrap_or_else(|| DEFAULT_CONDITION.to_owned());
            *counts.entry((scenario, condition)).or_default() += 1;
        }
        for ((scenario, condition), count) in counts {
            tallies::count_abandoned::<DB>(&mut *tx, &scenario, &condition, count).await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// A waiting session of a scenario takes what its scenario's
    /// computation came to; whether it was still waiting.
    pub(super) async fn adopt(
        &self,
        id: &str,
        adoption: &Adoption<'_>,
    ) -> Result<bool, StoreError> {
        let _writing = self.writing().await;
        let now = now_rfc3339();
        let mut tx = self.pool.begin().await?;
        let adopted = match adoption {
            Adoption::Computed { start, warnings } => {
                let step = json_text(start.step)?;
                let warnings = json_text(warnings)?;
                let progress = start.progress.map(|p| json_text(&p)).transpose()?;
                let options = json_text(start.options)?;
                let adopted = sqlx::query(
                    "UPDATE sessions SET status = $2, prior_version = $3, step = $4,
                            warnings = $5, updated_at = $6, progress = $7,
                            finished_at = CASE WHEN $2 = 'finished' THEN $6 END, options = $8
                     WHERE id = $1 AND status = 'queued'",
                )
                .bind(id)
                .bind(start.status)
                .bind(start.prior_version)
                .bind(JsonText(&step))
                .bind(JsonText(&warnings))
                .bind(now.as_str())
                .bind(progress.as_deref().map(JsonText))
                .bind(JsonText(&options))
                .execute(&mut *tx)
                .await?;
                let finished = start.status == Status::Finished;
                match tallies::outcome_kind(start.step).filter(|_| finished) {
                    Some(kind) if adopted.rows_affected() == 1 => {
                        tallies::count_finish::<DB>(&mut *tx, id, 1, kind).await?
                    }
                    _ => {}
                }
                adopted
            }
            Adoption::Failed(reason) => {
                sqlx::query(
                    "UPDATE sessions SET status = 'failed', failure = $2, updated_at = $3
                     WHERE id = $1 AND status = 'queued'",
                )
                .bind(id)
                .bind(*reason)
                .bind(now.as_str())
                .execute(&mut *tx)
                .await?
            }
        };
        tx.commit().await?;
        Ok(adopted.rows_affected() == 1)
    }

    /// How many sessions a scenario has, how many finished and how many
    /// were abandoned, from its tallies.
    pub(super) async fn session_counts(&self, scenario: &str) -> Result<SessionCounts, StoreError> {
        sqlx::query_as(
            "SELECT CAST(COALESCE(SUM(sessions), 0) AS BIGINT) AS sessions,
                    CAST(COALESCE(SUM(finished), 0) AS BIGINT) AS finished,
                    CAST(COALESCE(SUM(abandoned), 0) AS BIGINT)
                    + (SELECT COUNT(*) FROM sessions
                       WHERE scenario_id = $1 AND status = 'awaiting_answer'
                         AND abandons_at <= $2 AND abandon_counted_at IS NULL) AS abandoned
             FROM scenario_tallies WHERE scenario_id = $1",
        )
        .bind(scenario)
        .bind(now_millis())
        .fetch_one(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    /// How many rows each status has, sessions and scenarios together.
    pub(super) async fn status_counts(&self) -> Result<Vec<(Status, i64)>, StoreError> {
        sqlx::query_as("SELECT status, COUNT(*) FROM sessions GROUP BY status")
            .fetch_all(&self.pool)
            .await
            .map_err(StoreError::from)
    }

    /// A stored version of a condition's prior; with no version, the latest.
    pub(super) async fn prior(
        &self,
        scenario: &str,
        condition: &str,
        version: Option<i64>,
    ) -> Result<Option<PriorRow>, StoreError> {
        sqlx::query_as(
            "SELECT version, sessions_used, prior FROM scenario_priors
             WHERE scenario_id = $1 AND condition = $3 AND ($2 IS NULL OR version = $2)
             ORDER BY version DESC LIMIT 1",
        )
        .bind(scenario)
        .bind(version)
        .bind(condition)
        .fetch_optional(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    /// Stores a new version of a scenario's prior unless that version
    /// exists already (another fit of the same sessions stored it) or the
    /// scenario is gone; whether it was stored.
    pub(super) async fn insert_prior(
        &self,
        scenario: &str,
        condition: &str,
        row: &PriorRow,
    ) -> Result<bool, StoreError> {
        let _writing = self.writing().await;
        sqlx::query(
            "INSERT INTO scenario_priors
                 (scenario_id, version, sessions_used, prior, created_at, condition)
             SELECT $1, $2, $3, $4, $5, $6 WHERE EXISTS (SELECT 1 FROM sessions WHERE id = $1)
             ON CONFLICT DO NOTHING",
        )
        .bind(scenario)
        .bind(row.version)
        .bind(row.sessions_used)
        .bind(row.prior.as_str())
        .bind(now_rfc3339().as_str())
        .bind(condition)
        .execute(&self.pool)
        .await
        .map_err(StoreError::from)
        .map(|r| r.rows_affected() == 1)
    }

    /// Deletes a row of `kind` with its answers (a scenario: with its
    /// sessions and priors); whether it existed.
    pub(super) async fn delete(&self, id: &str, kind: RowKind) -> Result<bool, StoreError> {
        let _writing = self.writing().await;
        retrying_conflicts(|| self.delete_once(id, kind)).await
    }

    async fn delete_once(&self, id: &str, kind: RowKind) -> Result<bool, StoreError> {
        let mut tx = self.pool.begin().await?;
        let found: Option<DeletedRow> = sqlx::query_as(self.statements.deleted_row)
            .bind(id)
            .bind(kind)
            .fetch_optional(&mut *tx)
            .await?;
        if let Some(row) = &found {
            tallies::uncount::<DB>(&mut *tx, id, row).await?;
        }
        let deleted = sqlx::query("DELETE FROM sessions WHERE id = $1 AND kind = $2")
            .bind(id)
            .bind(kind)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(deleted.rows_affected() > 0)
    }

    /// Records a change to an answer ([`answer_changes::record`]), in one
    /// transaction that runs again where PostgreSQL ends it as a conflict.
    pub(super) async fn record_change(
        &self,
        change: &RecordedAnswer,
    ) -> Result<Recorded, StoreError> {
        let _writing = self.writing().await;
        retrying_conflicts(|| async {
            let now = now_rfc3339();
            let mut tx = self.pool.begin().await?;
            let recorded =
                answer_changes::record::<DB>(&mut tx, self.statements.changed_row, change, &now)
                    .await?;
            tx.commit().await?;
            Ok(recorded)
        })
        .await
    }

    /// Scenario `scenario`'s tallies, in one snapshot.
    pub(super) async fn tallies(&self, scenario: &str) -> Result<Tallies, StoreError> {
        let mut tx = self.pool.begin().await?;
        if let Some(snapshot) = self.statements.read_snapshot {
            sqlx::query(snapshot).execute(&mut *tx).await?;
        }
        let tallies = tallies::read::<DB>(&mut *tx, scenario, now_millis()).await?;
        tx.commit().await?;
        Ok(tallies)
    }

    /// What the key with `digest` opens.
    pub(super) async fn access(&self, digest: &str) -> Result<Option<AccessRow>, StoreError> {
        access::lookup(&self.pool, digest).await
    }

    /// Stores another key of an existing session.
    pub(super) async fn add_key(
        &self,
        digest: &str,
        kind: KeyKind,
        session: &str,
    ) -> Result<(), StoreError> {
        let _writing = self.writing().await;
        let mut connection = self.pool.acquire().await?;
        access::add_key::<DB>(
            &mut connection,
            digest,
            kind.as_str(),
            session,
            now_millis(),
        )
        .await
    }

    /// The session a participant joined a scenario in.
    pub(super) async fn joined(
        &self,
        scenario: &str,
        participant: &str,
    ) -> Result<Option<String>, StoreError> {
        joins::joined(&self.pool, scenario, participant).await
    }

    /// Closes a scenario to joins; whether it exists.
    pub(super) async fn close_scenario(&self, id: &str) -> Result<bool, StoreError> {
        let _writing = self.writing().await;
        joins::close(&self.pool, id, &now_rfc3339()).await
    }

    /// A scenario's secret and join key generation.
    pub(super) async fn scenario_keys(&self, id: &str) -> Result<Option<ScenarioKeys>, StoreError> {
        access::scenario_keys(&self.pool, id).await
    }

    /// Moves a scenario's join key on to its next generation.
    pub(super) async fn replace_join_key(
        &self,
        id: &str,
    ) -> Result<Option<ScenarioKeys>, StoreError> {
        let _writing = self.writing().await;
        let mut tx = self.pool.begin().await?;
        let moved = access::replace_join_key::<DB>(&mut tx, id, now_millis()).await?;
        tx.commit().await?;
        Ok(moved)
    }

    /// Inserts one prepared session on `connection`, inside the transaction of
    /// a batch of inserts (which, on PostgreSQL, holds the creation lock):
    /// what the store's insert answers for it.
    /// Stores one new session, and notes in `joined` what its scenario's
    /// tallies count of it (the caller counts them after the batch).
    async fn insert_row(
        connection: &mut DB::Connection,
        row: &PreparedInsert,
        joined: &mut Vec<(TallyKey, String, Option<&'static str>)>,
    ) -> Result<Inserted, StoreError> {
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
                joins::joined::<DB, _>(&mut *connection, scenario, participant).await?
            {
                return Ok(Inserted::Rejoined(id));
            }
        }
        if let Some(scenario) = &row.scenario_id {
            // This batch's joins are tallied once it is done.
            let pending = joined
                .iter()
                .filter(|(k, ..)| k.scenario == *scenario)
                .count();
            if let Some(refused) =
                Self::refusal(&mut *connection, scenario, row.max_sessions, pending as i64).await?
            {
                return Ok(refused);
            }
        }
        let place = match (&row.scenario_id, &row.assignment) {
            (Some(scenario), Some(assignment)) => {
                Self::assign(&mut *connection, scenario, assignment, &row.starts, row.now).await?
            }
            _ => Place::Only,
        };
        let condition = place.condition();
        let Some(start) = row.starts.get(condition) else {
            return Err(StoreError::Miscounted(
                "a join was assigned to a condition its scenario lacks",
            ));
        };
        let stored: Option<(String,)> = sqlx::query_as(INSERT_SESSION)
            .bind(row.id.as_str())
            .bind(row.created_at.as_str())
            .bind(start.status.as_str())
            .bind(row.request.as_str())
            .bind(JsonText(&start.options))
            .bind(JsonText(&row.warnings))
            .bind(row.expires_at)
            .bind(row.kind)
            .bind(row.name.as_deref())
            .bind(row.scenario_id.as_deref())
            .bind(start.prior_version)
            .bind(start.step.as_deref().map(JsonText))
            .bind(start.finished_at.as_deref())
            .bind(row.now)
            .bind(row.capacity)
            .bind(start.progress.as_deref().map(JsonText))
            .bind(row.participant.as_deref())
            .bind(row.attributes.as_deref())
            .bind(row.consented_at.as_deref())
            .bind(row.secret.as_deref())
            .bind(row.abandon_after)
            .bind(row.abandons_at)
            .bind(start.condition.as_deref())
            .fetch_optional(&mut *connection)
            .await?;
        if stored.is_none() {
            return Ok(Inserted::Full);
        }
        if let Some(scenario) = &row.scenario_id {
            Self::take_place(&mut *connection, scenario, &row.id, &place).await?;
            let key = TallyKey {
                scenario: scenario.clone(),
                condition: (start.condition.clone())
                    .unwrap_or_else(|| DEFAULT_CONDITION.to_owned()),
            };
            joined.push((key, row.id.clone(), start.outcome_kind));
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
        Ok(Inserted::New { condition })
    }

    /// The place of a join in scenario `scenario`'s assignment, inside the
    /// batch's transaction (which holds the creation lock on PostgreSQL,
    /// the one writer on SQLite, so that joins take places in the order
    /// they commit): an abandoned session's condition first when the
    /// scenario replaces them, else the next place in its permuted blocks.
    async fn assign(
        connection: &mut DB::Connection,
        scenario: &str,
        assignment: &Assignment,
        starts: &[PreparedStart],
        now: i64,
    ) -> Result<Place, StoreError> {
        if assignment.replace_abandoned {
            let abandoned: Option<(String, Option<String>)> = sqlx::query_as(
                "SELECT id, condition FROM sessions
                 WHERE scenario_id = $1 AND replaced_by IS NULL
                   AND status = 'awaiting_answer' AND abandons_at IS NOT NULL
                   AND abandons_at <= $2
                 ORDER BY abandons_at, seq LIMIT 1",
            )
            .bind(scenario)
            .bind(now)
            .fetch_optional(&mut *connection)
            .await?;
            if let Some((session, condition)) = abandoned {
                let condition = (starts.iter())
                    .position(|s| s.condition == condition)
                    .unwrap_or(0);
                return Ok(Place::Replacing { session, condition });
            }
        }
        let (joins,): (i64,) = sqlx::query_as("SELECT joins FROM sessions WHERE id = $1")
            .bind(scenario)
            .fetch_one(&mut *connection)
            .await?;
        let condition = assignment.order.condition_of(joins.max(0) as u64);
        Ok(Place::Next { condition })
    }

    /// Records that a stored join took `place`.
    async fn take_place(
        connection: &mut DB::Connection,
        scenario: &str,
        session: &str,
        place: &Place,
    ) -> Result<(), StoreError> {
        match place {
            Place::Only => Ok(()),
            Place::Next { .. } => {
                sqlx::query("UPDATE sessions SET joins = joins + 1 WHERE id = $1")
                    .bind(scenario)
                    .execute(&mut *connection)
                    .await?;
                Ok(())
            }
            Place::Replacing { session: old, .. } => {
                sqlx::query("UPDATE sessions SET replaced_by = $2 WHERE id = $1")
                    .bind(old.as_str())
                    .bind(session)
                    .execute(&mut *connection)
                    .await?;
                Ok(())
            }
        }
    }

    /// Why a join to `scenario` is refused, inside the batch's transaction
    /// (which holds the creation lock on PostgreSQL, the one writer on SQLite):
    /// the scenario was closed, or holds `max_sessions` sessions already
    /// (its tallied ones and the batch's `pending` ones).
    async fn refusal(
        connection: &mut DB::Connection,
        scenario: &str,
        max_sessions: Option<i64>,
        pending: i64,
    ) -> Result<Option<Inserted>, StoreError> {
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
        let (count,): (i64,) = sqlx::query_as(
            "SELECT CAST(COALESCE(SUM(sessions), 0) AS BIGINT) FROM scenario_tallies
             WHERE scenario_id = $1",
        )
        .bind(scenario)
        .fetch_one(&mut *connection)
        .await?;
        Ok((count + pending >= max).then_some(Inserted::ScenarioFull))
    }
}
