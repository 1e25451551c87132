//! Sessions in SQLite (WAL, `synchronous=FULL`), for one process (the lock
//! file sees to that): a worker claims the oldest queued session with one
//! `UPDATE … RETURNING`, and answers are group-committed.

use super::error::StoreError;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::types::Json;
use sqlx::{Sqlite, SqlitePool};

use super::group_commit::Queue;
use super::idempotency::IdempotencyKey;
use super::migrations;
use super::prepared_insert::PreparedInsert;
use super::records::{
    Computed, Inserted, Job, NewSession, Recorded, RecordedAnswer, StoredSession, StudyRecord,
    StudyStatuses,
};
use super::tables::{Tables, SQLITE_DIALECT};
use super::tallies;
use crate::clock::{now_millis, now_rfc3339};
use crate::views::status::Progress;
use implicit_goals_core::strategy::knowledge::Answer;

/// An answer's `is_subgoal` as JSON text: `true`, `false`, or `null` for
/// "not sure".
macro_rules! answer_json {
    () => {
        "CASE is_subgoal WHEN 1 THEN 'true' WHEN 0 THEN 'false' ELSE 'null' END"
    };
}

/// The SQLite store.
#[derive(Debug, Clone)]
pub struct SqliteStore {
    pool: SqlitePool,
    /// The statements both databases share, on this pool.
    pub(super) tables: Tables<sqlx::Sqlite>,
    /// Held by every write: SQLite takes one writer at a time, and waiting
    /// here is a queue, where waiting in SQLite's busy handler is sleeping
    /// and retrying.
    writes: Arc<tokio::sync::Mutex<()>>,
    /// Answers waiting for the next group commit.
    answers: Queue<RecordedAnswer, Recorded>,
    /// Sessions waiting for the next group commit of inserts.
    inserts: Queue<PreparedInsert, Inserted>,
}

impl SqliteStore {
    /// Opens (creating if missing) and migrates the database at `url`.
    pub async fn connect(url: &str) -> Result<SqliteStore, StoreError> {
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(Duration::from_secs(10))
            .foreign_keys(true)
            // Reads map the file instead of copying pages through read(2)
            // into each connection's cache: answers read a row each.
            .pragma("mmap_size", "268435456");
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            // A file's connection does not go stale; testing each one on
            // acquire is a round trip to its worker thread per query.
            .test_before_acquire(false)
            .connect_with(options)
            .await?;
        migrations::migrate(
            &pool,
            &migrations::SQLITE,
            migrations::SQLITE_REWORDED,
            "SELECT EXISTS (SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = '_sqlx_migrations')",
        )
        .await?;
        let writes = Arc::new(tokio::sync::Mutex::new(()));
        Ok(SqliteStore {
            tables: Tables::new(pool.clone(), Some(writes.clone()), SQLITE_DIALECT),
            pool,
            writes,
            answers: Queue::new("an answer"),
            inserts: Queue::new("an insert"),
        })
    }

    /// Stores a new session unless `capacity` unexpired sessions are
    /// stored already (checked and inserted in one statement). With an
    /// idempotency key, a key seen within [`IDEMPOTENCY_WINDOW_MS`] answers
    /// instead: its session for the same body, a refusal for another; the
    /// key and the session are stored in one transaction.
    ///
    /// Group-committed ([`Queue::commit`]) under the one write lock, each
    /// session checked in turn.
    pub async fn insert(
        &self,
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Inserted, StoreError> {
        let row = PreparedInsert::of(new, capacity, key)?;
        let tables = self.tables.clone();
        self.inserts
            .commit(row, &self.writes, move |rows| {
                let tables = tables.clone();
                async move { tables.insert_rows(&rows).await }
            })
            .await
    }

    /// The session unless it expired by `now` (milliseconds).
    pub(super) async fn fetch(
        &self,
        id: &str,
        now: i64,
    ) -> Result<Option<StoredSession>, StoreError> {
        sqlx::query_as::<_, StoredSession>(concat!(
            "SELECT id, created_at, status, request, options, warnings, progress, analysis,
                    results, step, failure, expires_at, kind, scenario_id, prior_version, name,
                    participant, abandons_at, abandon_after, closed_at, condition, answer_count,
                    (SELECT json_group_array(json_array(state, json(",
            answer_json!(),
            ")) ORDER BY position)
                     FROM answers WHERE session_id = sessions.id AND replaced_at IS NULL)
                    AS answers
             FROM sessions WHERE id = $1 AND (expires_at IS NULL OR expires_at > $2)"
        ))
        .bind(id)
        .bind(now)
        .fetch_optional(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    /// Puts sessions a crashed or stopped process was computing back in the queue.
    pub async fn requeue_interrupted(&self) -> Result<u64, StoreError> {
        let _writing = self.writes.lock().await;
        sqlx::query(
            "UPDATE sessions SET status = 'queued', updated_at = $1 WHERE status = 'computing'",
        )
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map_err(StoreError::from)
        .map(|r| r.rows_affected())
    }

    /// Claims the oldest queued session, atomically.
    pub async fn claim(&self) -> Result<Option<Job>, StoreError> {
        let _writing = self.writes.lock().await;
        sqlx::query_as::<_, Job>(
            "UPDATE sessions SET status = 'computing', attempts = attempts + 1, updated_at = $1
             WHERE seq = (SELECT seq FROM sessions WHERE status = 'queued' AND scenario_id IS NULL
                          ORDER BY seq LIMIT 1)
             RETURNING id, request, kind",
        )
        .bind(now_rfc3339())
        .fetch_optional(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    /// Puts one session back in the queue (its computation was interrupted).
    pub async fn requeue(&self, id: &str) -> Result<(), StoreError> {
        let _writing = self.writes.lock().await;
        sqlx::query(
            "UPDATE sessions SET status = 'queued', updated_at = $2 WHERE id = $1 AND status = 'computing'",
        )
        .bind(id)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map_err(StoreError::from)
        .map(|_| ())
    }

    /// Stores a finished computation.
    pub async fn complete(&self, id: &str, computed: &Computed) -> Result<bool, StoreError> {
        let _writing = self.writes.lock().await;
        sqlx::query(
            "UPDATE sessions SET status = $2, progress = $3, analysis = $4, step = $5,
                    warnings = $6, updated_at = $7
             WHERE id = $1 AND status = 'computing'",
        )
        .bind(id)
        .bind(computed.status)
        .bind(Json(&computed.progress))
        .bind(&computed.analysis)
        .bind(Json(&computed.step))
        .bind(Json(&computed.warnings))
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map_err(StoreError::from)
        .map(|r| r.rows_affected() == 1)
    }

    /// Marks a computation failed.
    pub async fn fail(
        &self,
        id: &str,
        reason: &str,
        progress: Option<Progress>,
    ) -> Result<bool, StoreError> {
        let _writing = self.writes.lock().await;
        sqlx::query(
            "UPDATE sessions SET status = 'failed', failure = $2, progress = COALESCE($3, progress),
                    updated_at = $4
             WHERE id = $1 AND status = 'computing'",
        )
        .bind(id)
        .bind(reason)
        .bind(progress.map(Json))
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map_err(StoreError::from)
        .map(|r| r.rows_affected() == 1)
    }

    /// Appends an answer and stores the step it leads to (and the analysis,
    /// when computing the step changed it, and the new expiry): once this
    /// returns `Ok`, the answer is durable.
    ///
    /// Group-committed ([`Queue::commit`]) under the one write lock.
    pub async fn record_answer(&self, answer: RecordedAnswer) -> Result<Recorded, StoreError> {
        let store = self.clone();
        self.answers
            .commit(answer, &self.writes, move |answers| {
                let store = store.clone();
                async move { store.insert_answers(&answers).await }
            })
            .await
    }

    /// Stores each answer whose session still takes answers (the sweep
    /// may have marked it abandoned since it was read), with its step and,
    /// for a scenario's session it finishes, its tallies.
    async fn insert_answers(
        &self,
        answers: &[Arc<RecordedAnswer>],
    ) -> Result<Vec<Recorded>, StoreError> {
        let now = now_rfc3339();
        let mut tx = self.pool.begin().await?;
        let mut results = Vec::with_capacity(answers.len());
        for answer in answers {
            // An asked question was shown when the session last changed:
            // its start, or the answer before.
            let shown: Option<(String, Option<i64>)> =
                sqlx::query_as("SELECT updated_at, abandon_counted_at FROM sessions WHERE id = $1")
                    .bind(&answer.session)
                    .fetch_optional(&mut *tx)
                    .await?;
            let shown_at = match shown {
                None => {
                    results.push(Recorded::Gone);
                    continue;
                }
                Some((_, Some(_))) => {
                    results.push(Recorded::Stale);
                    continue;
                }
                Some((updated_at, _)) => updated_at,
            };
            // One writer: the next position is the one after the last.
            sqlx::query(
                "INSERT INTO answers (session_id, position, state, is_subgoal, answered_at, asked,
                                      asked_at, response_ms)
                 VALUES ($1, (SELECT COALESCE(MAX(position) + 1, 0) FROM answers
                              WHERE session_id = $1),
                         $2, $3, $4, $5, CASE WHEN $5 THEN $6 END, $7)",
            )
            .bind(&answer.session)
            .bind(&answer.state)
            .bind(answer.change.given().and_then(Answer::is_subgoal))
            .bind(&now)
            .bind(answer.asked)
            .bind(&shown_at)
            .bind(answer.response_ms)
            .execute(&mut *tx)
            .await?;
            sqlx::query(
                "UPDATE sessions SET status = $2, step = $3, updated_at = $4,
                        answer_count = answer_count + 1,
                        analysis = COALESCE($5, analysis), expires_at = $6,
                        warnings = COALESCE($7, warnings), abandons_at = $8,
                        finished_at = CASE WHEN $2 = 'finished' THEN $4 ELSE finished_at END
                 WHERE id = $1",
            )
            .bind(&answer.session)
            .bind(answer.status)
            .bind(Json(&answer.step))
            .bind(&now)
            .bind(&answer.analysis)
            .bind(answer.expires_at)
            .bind(answer.warnings.as_ref().map(Json))
            .bind(answer.abandons_at)
            .execute(&mut *tx)
            .await?;
            if let Some((_, kind)) = answer.tallied_finish() {
                tallies::count_finish::<Sqlite>(&mut tx, &answer.session, 1, kind).await?;
            }
            results.push(Recorded::Stored);
        }
        tx.commit().await?;
        Ok(results)
    }

    /// Up to `limit` sessions of a scenario of `statuses` after `after` (a
    /// `seq`), oldest first.
    pub async fn study_sessions(
        &self,
        scenario: &str,
        statuses: StudyStatuses,
        after: i64,
        limit: i64,
    ) -> Result<Vec<StudyRecord>, StoreError> {
        sqlx::query_as::<_, StudyRecord>(concat!(
            "SELECT seq, id, status, created_at, finished_at, prior_version, name, condition, step,
                    participant, attributes, consented_at, abandons_at,
                    (SELECT json_group_array(json_array(
                        state, json(",
            answer_json!(),
            "),
                        answered_at,
                        CASE WHEN asked IS NULL THEN NULL
                             WHEN asked THEN json('true') ELSE json('false') END,
                        asked_at, response_ms, replaced_at)
                        ORDER BY position)
                     FROM answers WHERE session_id = sessions.id) AS answers
             FROM sessions
             WHERE scenario_id = $1 AND seq > $2
               AND CASE $4 WHEN 0 THEN status = 'finished'
                           WHEN 1 THEN status = 'finished'
                                OR (status = 'awaiting_answer' AND abandons_at <= $5)
                           ELSE 1 END
             ORDER BY seq LIMIT $3"
        ))
        .bind(scenario)
        .bind(after)
        .bind(limit)
        .bind(statuses.code())
        .bind(now_millis())
        .fetch_all(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    /// Writes a consistent copy of the database to `destination` while the
    /// service keeps running (SQLite's `VACUUM INTO`). The file must not exist.
    pub async fn backup(&self, destination: &str) -> Result<(), StoreError> {
        sqlx::query("VACUUM INTO $1")
            .bind(destination)
            .execute(&self.pool)
            .await
            .map_err(StoreError::from)
            .map(|_| ())
    }

    /// Closes the pool, flushing the WAL.
    pub async fn close(&self) {
        self.pool.close().await;
    }
}
