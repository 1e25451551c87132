//! Sessions in PostgreSQL, shared by any number of processes (README, "Several processes").
//!
//! - A worker claims the oldest queued session, or one whose lease ran
//!   out, with `FOR UPDATE SKIP LOCKED`, and holds it under a lease (the
//!   database's clock) that it renews while it computes; it stores the
//!   result only while it still holds the lease.
//! - An answer takes the session's row lock inside its transaction and is
//!   stored only at the position it was decided for, so answers to one
//!   session are applied one at a time across processes.
//! - A trigger announces every change on the channel `implicit_goals`;
//!   [`ChangeFeed`] listens, so waits in every process wake.
//!
//! JSON columns are `json` and written from text (`$n::json`): `jsonb`
//! would reorder the keys of the bodies we give back.

use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use sqlx::postgres::{PgConnectOptions, PgListener, PgPool, PgPoolOptions};

use super::group_commit::Queue;
use super::idempotency::{self, IdempotencyKey, IDEMPOTENCY_WINDOW_MS};
use super::migrations;
use super::prepared_insert::json_text;
use super::prepared_insert::PreparedInsert;
use super::records::{
    Adoption, Change, Computed, FinishedRow, Inserted, Job, NewSession, PriorRow, Recorded,
    RecordedAnswer, SessionCounts, StoredSession,
};
use crate::clock::{now_millis, now_rfc3339};
use crate::views::status::Progress;

/// The channel the trigger of migration 0001 announces changes on.
const CHANNEL: &str = "implicit_goals";

/// The advisory lock that serializes session creation across processes,
/// so that the capacity check and idempotency keys hold exactly.
const CREATION_LOCK: i64 = 0x1d5e_5510;

/// How long a request waits for a connection before it is a `503`.
const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(5);

/// The PostgreSQL store.
#[derive(Debug, Clone)]
pub struct PgStore {
    pool: PgPool,
    /// This process, as the owner of its leases.
    owner: String,
    /// Milliseconds a lease lasts without renewal.
    lease_ms: i64,
    /// Held by the process's one committer of answers.
    committing_answers: Arc<tokio::sync::Mutex<()>>,
    /// Answers waiting for the next group commit.
    answers: Queue<RecordedAnswer, Recorded>,
    /// Held by the process's one committer of new sessions.
    committing_inserts: Arc<tokio::sync::Mutex<()>>,
    /// New sessions waiting for the next group commit.
    inserts: Queue<PreparedInsert, Inserted>,
}

impl PgStore {
    /// Connects to and migrates the database at `url`.
    pub async fn connect(url: &str, lease: Duration) -> Result<PgStore, sqlx::Error> {
        let connect = PgConnectOptions::from_str(url)?.application_name("implicit-goals");
        let pool = PgPoolOptions::new()
            .max_connections(16)
            .acquire_timeout(ACQUIRE_TIMEOUT)
            // A ping per acquire is a round trip per query; a connection
            // that a database restart dropped fails its next query
            // instead, which is a 503 to retry, and is not used again.
            .test_before_acquire(false)
            .connect_with(connect)
            .await?;
        // Migrations take an advisory lock: processes starting together
        // migrate once.
        migrations::migrate(
            &pool,
            &migrations::POSTGRES,
            migrations::POSTGRES_REWORDED,
            "SELECT to_regclass('_sqlx_migrations') IS NOT NULL",
        )
        .await?;
        Ok(PgStore {
            pool,
            owner: uuid::Uuid::new_v4().to_string(),
            lease_ms: i64::try_from(lease.as_millis()).unwrap_or(i64::MAX).max(1),
            committing_answers: Default::default(),
            answers: Queue::new("an answer"),
            committing_inserts: Default::default(),
            inserts: Queue::new("an insert"),
        })
    }

    pub(super) async fn ping(&self) -> Result<(), sqlx::Error> {
        sqlx::query("SELECT 1")
            .execute(&self.pool)
            .await
            .map(|_| ())
    }

    /// Group-committed ([`Queue::commit`]): one transaction takes the
    /// creation lock once for the sessions that came together, and checks
    /// each in turn.
    pub(super) async fn insert(
        &self,
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Inserted, sqlx::Error> {
        let row = PreparedInsert::of(new, capacity, key)?;
        let store = self.clone();
        self.inserts
            .commit(row, &self.committing_inserts, move |rows| {
                let store = store.clone();
                async move { store.insert_rows(&rows).await }
            })
            .await
    }

    async fn insert_rows(
        &self,
        rows: &[Arc<PreparedInsert>],
    ) -> Result<Vec<Inserted>, sqlx::Error> {
        let mut tx = self.pool.begin().await?;
        sqlx::query("SELECT pg_advisory_xact_lock($1)")
            .bind(CREATION_LOCK)
            .execute(&mut *tx)
            .await?;
        let mut results = Vec::with_capacity(rows.len());
        for row in rows {
            results.push(insert_row(&mut tx, row).await?);
        }
        tx.commit().await?;
        Ok(results)
    }

    pub(super) async fn fetch(
        &self,
        id: &str,
        now: i64,
    ) -> Result<Option<StoredSession>, sqlx::Error> {
        sqlx::query_as::<_, StoredSession>(
            "SELECT id, created_at, status, request, options, warnings, progress, analysis,
                    results, step, failure, expires_at, kind, scenario_id, prior_version, name,
                    COALESCE((SELECT json_agg(json_build_array(state, is_subgoal) ORDER BY position)
                              FROM answers WHERE session_id = sessions.id)::text, '[]') AS answers
             FROM sessions WHERE id = $1 AND (expires_at IS NULL OR expires_at > $2)",
        )
        .bind(id)
        .bind(now)
        .fetch_optional(&self.pool)
        .await
    }

    pub(super) async fn evict_expired(&self) -> Result<u64, sqlx::Error> {
        let now = now_millis();
        sqlx::query("DELETE FROM idempotency_keys WHERE created_at <= $1")
            .bind(now - IDEMPOTENCY_WINDOW_MS)
            .execute(&self.pool)
            .await?;
        // A scenario goes only once none of its sessions is left.
        sqlx::query(
            "DELETE FROM sessions WHERE expires_at <= $1
             AND NOT EXISTS (SELECT 1 FROM sessions AS s WHERE s.scenario_id = sessions.id
                             AND (s.expires_at IS NULL OR s.expires_at > $1))",
        )
        .bind(now)
        .execute(&self.pool)
        .await
        .map(|r| r.rows_affected())
    }

    pub(super) async fn claim(&self) -> Result<Option<Job>, sqlx::Error> {
        sqlx::query_as::<_, Job>(
            "UPDATE sessions
             SET status = 'computing', attempts = attempts + 1, updated_at = $1,
                 lease_owner = $2, lease_until = clock_timestamp() + $3 * interval '1 millisecond'
             WHERE seq = (SELECT seq FROM sessions
                          WHERE (status = 'queued' AND scenario_id IS NULL)
                             OR (status = 'computing' AND lease_until < clock_timestamp())
                          ORDER BY seq LIMIT 1
                          FOR UPDATE SKIP LOCKED)
             RETURNING id, request, kind",
        )
        .bind(now_rfc3339())
        .bind(&self.owner)
        .bind(self.lease_ms)
        .fetch_optional(&self.pool)
        .await
    }

    pub(super) async fn renew(
        &self,
        id: &str,
        progress: Option<Progress>,
    ) -> Result<bool, sqlx::Error> {
        sqlx::query(
            "UPDATE sessions
             SET lease_until = clock_timestamp() + $3 * interval '1 millisecond',
                 progress = COALESCE($4::json, progress)
             WHERE id = $1 AND status = 'computing' AND lease_owner = $2",
        )
        .bind(id)
        .bind(&self.owner)
        .bind(self.lease_ms)
        .bind(progress.map(|p| json_text(&p)).transpose()?)
        .execute(&self.pool)
        .await
        .map(|r| r.rows_affected() == 1)
    }

    pub(super) async fn requeue(&self, id: &str) -> Result<(), sqlx::Error> {
        sqlx::query(
            "UPDATE sessions SET status = 'queued', updated_at = $3, lease_owner = NULL,
                    lease_until = NULL
             WHERE id = $1 AND status = 'computing' AND lease_owner = $2",
        )
        .bind(id)
        .bind(&self.owner)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map(|_| ())
    }

    pub(super) async fn complete(
        &self,
        id: &str,
        computed: &Computed,
    ) -> Result<bool, sqlx::Error> {
        sqlx::query(
            "UPDATE sessions SET status = $3, progress = $4::json, analysis = $5,
                    results = $6::json, step = $7::json, warnings = $8::json, updated_at = $9,
                    lease_owner = NULL, lease_until = NULL
             WHERE id = $1 AND status = 'computing' AND lease_owner = $2",
        )
        .bind(id)
        .bind(&self.owner)
        .bind(computed.status)
        .bind(json_text(&computed.progress)?)
        .bind(&computed.analysis)
        .bind(json_text(&computed.results)?)
        .bind(json_text(&computed.step)?)
        .bind(json_text(&computed.warnings)?)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map(|r| r.rows_affected() == 1)
    }

    pub(super) async fn fail(
        &self,
        id: &str,
        reason: &str,
        progress: Option<Progress>,
    ) -> Result<bool, sqlx::Error> {
        sqlx::query(
            "UPDATE sessions SET status = 'failed', failure = $3,
                    progress = COALESCE($4::json, progress), updated_at = $5,
                    lease_owner = NULL, lease_until = NULL
             WHERE id = $1 AND status = 'computing' AND lease_owner = $2",
        )
        .bind(id)
        .bind(&self.owner)
        .bind(reason)
        .bind(progress.map(|p| json_text(&p)).transpose()?)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map(|r| r.rows_affected() == 1)
    }

    /// Appends an answer at its position, under the session's row lock,
    /// and stores the step it leads to; once this returns
    /// `Ok(Recorded::Stored)` the answer is durable.
    ///
    /// Group-committed ([`Queue::commit`]): the sessions of a batch are
    /// locked in id order, so that two processes' batches never wait on
    /// each other in a cycle, and each answer is checked at its position
    /// as if alone (a stale or gone one stores nothing and the others go
    /// on).
    pub(super) async fn record_answer(
        &self,
        answer: RecordedAnswer,
    ) -> Result<Recorded, sqlx::Error> {
        let store = self.clone();
        self.answers
            .commit(answer, &self.committing_answers, move |answers| {
                let store = store.clone();
                async move { store.store_answers(&answers).await }
            })
            .await
    }

    /// Stores `answers` in one transaction of three
    /// statements whatever their number: the sessions' row locks, taken in
    /// id order, then the answers appended (see [`append_round`]). Answers
    /// to one session take one round each, in the order they came.
    async fn store_answers(
        &self,
        answers: &[Arc<RecordedAnswer>],
    ) -> Result<Vec<Recorded>, sqlx::Error> {
        let now = now_rfc3339();
        let mut tx = self.pool.begin().await?;
        // The row locks: whoever holds them is the only one appending to
        // these sessions until its commit. The positions are checked by the
        // statements that follow: a statement sees what was committed when
        // it began, so a check in the locking statement would miss the
        // answers committed by the holder it waited for.
        let ids: Vec<&str> = answers.iter().map(|a| a.session.as_str()).collect();
        let present: std::collections::HashSet<String> =
            sqlx::query_scalar("SELECT id FROM sessions WHERE id = ANY($1) ORDER BY id FOR UPDATE")
                .bind(&ids)
                .fetch_all(&mut *tx)
                .await?
                .into_iter()
                .collect();
        let mut results = vec![Recorded::Gone; answers.len()];
        let mut waiting: Vec<usize> = (0..answers.len())
            .filter(|&i| present.contains(&answers[i].session))
            .collect();
        while !waiting.is_empty() {
            let mut sessions = std::collections::HashSet::new();
            let (round, later): (Vec<usize>, Vec<usize>) = waiting
                .into_iter()
                .partition(|&i| sessions.insert(answers[i].session.as_str()));
            let round_answers: Vec<&RecordedAnswer> = round.iter().map(|&i| &*answers[i]).collect();
            let stored = append_round(&mut tx, &round_answers, &now).await?;
            for i in round {
                results[i] = if stored.contains(&answers[i].session) {
                    Recorded::Stored
                } else {
                    Recorded::Stale
                };
            }
            waiting = later;
        }
        tx.commit().await?;
        Ok(results)
    }

    pub(super) async fn adopt(
        &self,
        id: &str,
        adoption: &Adoption<'_>,
    ) -> Result<bool, sqlx::Error> {
        let now = now_rfc3339();
        let query = match adoption {
            Adoption::Computed { start, warnings } => sqlx::query(
                "UPDATE sessions SET status = $2, prior_version = $3,
                        step = $4::json, warnings = $5::json, updated_at = $6, progress = $7::json,
                        finished_at = CASE WHEN $2 = 'finished' THEN $6 END
                 WHERE id = $1 AND status = 'queued'",
            )
            .bind(id)
            .bind(start.status)
            .bind(start.prior_version)
            .bind(json_text(start.step)?)
            .bind(json_text(warnings)?)
            .bind(now)
            .bind(start.progress.map(|p| json_text(&p)).transpose()?),
            Adoption::Failed(reason) => sqlx::query(
                "UPDATE sessions SET status = 'failed', failure = $2, updated_at = $3
                 WHERE id = $1 AND status = 'queued'",
            )
            .bind(id)
            .bind(*reason)
            .bind(now),
        };
        query
            .execute(&self.pool)
            .await
            .map(|r| r.rows_affected() == 1)
    }

    pub(super) async fn finished_sessions(
        &self,
        scenario: &str,
        after: i64,
        limit: i64,
    ) -> Result<Vec<FinishedRow>, sqlx::Error> {
        sqlx::query_as::<_, FinishedRow>(
            "SELECT seq, id, created_at, finished_at, prior_version, name, step,
                    COALESCE((SELECT json_agg(json_build_array(state, is_subgoal, answered_at,
                                                               asked) ORDER BY position)
                              FROM answers WHERE session_id = sessions.id)::text, '[]') AS answers
             FROM sessions
             WHERE scenario_id = $1 AND status = 'finished' AND seq > $2
             ORDER BY seq LIMIT $3",
        )
        .bind(scenario)
        .bind(after)
        .bind(limit)
        .fetch_all(&self.pool)
        .await
    }

    pub(super) async fn session_counts(
        &self,
        scenario: &str,
    ) -> Result<SessionCounts, sqlx::Error> {
        sqlx::query_as::<_, SessionCounts>(
            "SELECT COUNT(*) AS sessions,
                    COUNT(*) FILTER (WHERE status = 'finished') AS finished
             FROM sessions WHERE scenario_id = $1",
        )
        .bind(scenario)
        .fetch_one(&self.pool)
        .await
    }

    pub(super) async fn prior(
        &self,
        scenario: &str,
        version: Option<i64>,
    ) -> Result<Option<PriorRow>, sqlx::Error> {
        sqlx::query_as::<_, PriorRow>(
            "SELECT version, sessions_used, prior FROM scenario_priors
             WHERE scenario_id = $1 AND ($2::bigint IS NULL OR version = $2)
             ORDER BY version DESC LIMIT 1",
        )
        .bind(scenario)
        .bind(version)
        .fetch_optional(&self.pool)
        .await
    }

    pub(super) async fn insert_prior(
        &self,
        scenario: &str,
        row: &PriorRow,
    ) -> Result<bool, sqlx::Error> {
        sqlx::query(
            "INSERT INTO scenario_priors (scenario_id, version, sessions_used, prior, created_at)
             SELECT $1, $2, $3, $4, $5 WHERE EXISTS (SELECT 1 FROM sessions WHERE id = $1)
             ON CONFLICT DO NOTHING",
        )
        .bind(scenario)
        .bind(row.version)
        .bind(row.sessions_used)
        .bind(&row.prior)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map(|r| r.rows_affected() == 1)
    }

    pub(super) async fn delete(&self, id: &str, kind: &str) -> Result<bool, sqlx::Error> {
        sqlx::query("DELETE FROM sessions WHERE id = $1 AND kind = $2")
            .bind(id)
            .bind(kind)
            .execute(&self.pool)
            .await
            .map(|r| r.rows_affected() > 0)
    }

    pub(super) async fn changes(&self) -> Result<ChangeFeed, sqlx::Error> {
        let mut listener = PgListener::connect_with(&self.pool).await?;
        listener.listen(CHANNEL).await?;
        Ok(ChangeFeed { listener })
    }

    pub(super) async fn close(&self) {
        self.pool.close().await;
    }
}

/// Inserts one prepared session inside `tx`, which holds the creation
/// lock: what [`PgStore::insert`] answers for it.
async fn insert_row(
    tx: &mut sqlx::Transaction<'_, sqlx::Postgres>,
    row: &PreparedInsert,
) -> Result<Inserted, sqlx::Error> {
    if let Some((key, body_hash)) = &row.key {
        let key = IdempotencyKey { key, body_hash };
        if let Some(known) = idempotency::known::<sqlx::Postgres>(&mut **tx, &key, row.now).await? {
            return Ok(known);
        }
    }
    let stored = sqlx::query(
        "INSERT INTO sessions (id, created_at, updated_at, status, request, options, warnings,
                               expires_at, kind, name, scenario_id, prior_version,
                               step, finished_at, progress)
         SELECT $1, $2, $2, $3, $4, $5::json, $6::json, $7, $8, $9, $10, $11,
                $12::json, $13, $16::json
         WHERE CASE WHEN (SELECT n FROM row_counts WHERE name = 'sessions') < $15 THEN TRUE
                    ELSE (SELECT COUNT(*) FROM sessions
                          WHERE expires_at IS NULL OR expires_at > $14) < $15 END",
    )
    .bind(&row.id)
    .bind(&row.created_at)
    .bind(row.status)
    .bind(&row.request)
    .bind(&row.options)
    .bind(&row.warnings)
    .bind(row.expires_at)
    .bind(row.kind)
    .bind(&row.name)
    .bind(&row.scenario_id)
    .bind(row.prior_version)
    .bind(&row.step)
    .bind(&row.finished_at)
    .bind(row.now)
    .bind(row.capacity)
    .bind(&row.progress)
    .execute(&mut **tx)
    .await?
    .rows_affected()
        == 1;
    if !stored {
        return Ok(Inserted::Full);
    }
    if let Some(scenario) = &row.scenario_id {
        // A scenario in use stays as long as a session of it would.
        sqlx::query(
            "UPDATE sessions SET expires_at = GREATEST(expires_at, $2)
             WHERE id = $1 AND expires_at IS NOT NULL AND $2 IS NOT NULL",
        )
        .bind(scenario)
        .bind(row.expires_at)
        .execute(&mut **tx)
        .await?;
    }
    if let Some((key, body_hash)) = &row.key {
        sqlx::query(
            "INSERT INTO idempotency_keys (key, body_hash, session_id, created_at)
             VALUES ($1, $2, $3, $4)
             ON CONFLICT (key) DO UPDATE
             SET body_hash = EXCLUDED.body_hash, session_id = EXCLUDED.session_id,
                 created_at = EXCLUDED.created_at",
        )
        .bind(key)
        .bind(body_hash)
        .bind(&row.id)
        .bind(row.now)
        .execute(&mut **tx)
        .await?;
    }
    Ok(Inserted::New)
}

/// Appends `answers`, to distinct sessions locked by `tx`, in one
/// statement: each is stored, with the step it leads to, only at the
/// position it was decided for. The sessions it stored.
async fn append_round(
    tx: &mut sqlx::Transaction<'_, sqlx::Postgres>,
    answers: &[&RecordedAnswer],
    now: &str,
) -> Result<std::collections::HashSet<String>, sqlx::Error> {
    let column = |f: fn(&RecordedAnswer) -> Option<String>| -> Vec<Option<String>> {
        answers.iter().map(|a| f(a)).collect()
    };
    let steps = answers
        .iter()
        .map(|a| json_text(&a.step))
        .collect::<Result<Vec<_>, _>>()?;
    let warnings = answers
        .iter()
        .map(|a| a.warnings.as_ref().map(json_text).transpose())
        .collect::<Result<Vec<_>, _>>()?;
    let stored: Vec<String> = sqlx::query_scalar(
        "WITH given AS (
             SELECT * FROM unnest($1::text[], $2::bigint[], $3::text[], $4::boolean[],
                                  $5::boolean[], $6::text[], $7::text[], $8::text[],
                                  $9::bigint[], $10::text[])
                 AS g(session_id, position, state, is_subgoal, asked, status, step,
                      analysis, expires_at, warnings)
         ),
         fresh AS (
             SELECT * FROM given
             WHERE position = (SELECT COUNT(*) FROM answers
                               WHERE answers.session_id = given.session_id)
         ),
         appended AS (
             INSERT INTO answers (session_id, position, state, is_subgoal, answered_at, asked)
             SELECT session_id, position, state, is_subgoal, $11, asked FROM fresh
         ),
         stepped AS (
             UPDATE sessions SET status = fresh.status, step = fresh.step::json,
                    updated_at = $11, analysis = COALESCE(fresh.analysis, sessions.analysis),
                    expires_at = fresh.expires_at,
                    warnings = COALESCE(fresh.warnings::json, sessions.warnings),
                    finished_at = CASE WHEN fresh.status = 'finished' THEN $11
                                       ELSE sessions.finished_at END
             FROM fresh WHERE sessions.id = fresh.session_id
         )
         SELECT session_id FROM fresh",
    )
    .bind(column(|a| Some(a.session.clone())))
    .bind(
        answers
            .iter()
            .map(|a| a.position as i64)
            .collect::<Vec<_>>(),
    )
    .bind(column(|a| Some(a.state.clone())))
    .bind(answers.iter().map(|a| a.is_subgoal).collect::<Vec<_>>())
    .bind(answers.iter().map(|a| a.asked).collect::<Vec<_>>())
    .bind(column(|a| Some(a.status.as_str().to_owned())))
    .bind(steps)
    .bind(column(|a| a.analysis.clone()))
    .bind(answers.iter().map(|a| a.expires_at).collect::<Vec<_>>())
    .bind(warnings)
    .bind(now)
    .fetch_all(&mut **tx)
    .await?;
    Ok(stored.into_iter().collect())
}

/// The changes committed by every process, from `LISTEN implicit_goals`.
pub struct ChangeFeed {
    listener: PgListener,
}

impl std::fmt::Debug for ChangeFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ChangeFeed")
    }
}

impl ChangeFeed {
    /// The next change. A lost connection is [`Change::Missed`] (what was
    /// announced meanwhile is gone); the next call connects again, every
    /// half second while the server is away.
    pub async fn next(&mut self) -> Change {
        loop {
            // Payloads this version does not write are skipped.
            match self.listener.try_recv().await {
                Ok(Some(notification)) => {
                    let payload = notification.payload();
                    if let Some(id) = payload.strip_prefix("q:") {
                        return Change::Queued(id.to_owned());
                    }
                    if let Some(id) = payload.strip_prefix("c:") {
                        return Change::Changed(id.to_owned());
                    }
                }
                Ok(None) => return Change::Missed,
                Err(e) => {
                    tracing::warn!(error = %e, "the change feed cannot reach the database");
                    tokio::time::sleep(Duration::from_millis(500)).await;
                    return Change::Missed;
                }
            }
        }
    }
}
