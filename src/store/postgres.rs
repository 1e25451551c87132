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
use std::time::Duration;

use sqlx::postgres::{PgConnectOptions, PgListener, PgPool, PgPoolOptions};

use super::idempotency::{self, IdempotencyKey, IDEMPOTENCY_WINDOW_MS};
use super::migrations;
use super::records::{
    Change, Computed, Inserted, Job, NewSession, Recorded, RecordedAnswer, StoredSession,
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
}

fn json_text<T: serde::Serialize>(value: &T) -> Result<String, sqlx::Error> {
    serde_json::to_string(value).map_err(|e| sqlx::Error::Encode(Box::new(e)))
}

impl PgStore {
    /// Connects to and migrates the database at `url`.
    pub async fn connect(url: &str, lease: Duration) -> Result<PgStore, sqlx::Error> {
        let connect = PgConnectOptions::from_str(url)?.application_name("implicit-goals");
        let pool = PgPoolOptions::new()
            .max_connections(16)
            .acquire_timeout(ACQUIRE_TIMEOUT)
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
        })
    }

    pub(super) async fn ping(&self) -> Result<(), sqlx::Error> {
        sqlx::query("SELECT 1")
            .execute(&self.pool)
            .await
            .map(|_| ())
    }

    pub(super) async fn insert(
        &self,
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Inserted, sqlx::Error> {
        let now = now_millis();
        let mut tx = self.pool.begin().await?;
        sqlx::query("SELECT pg_advisory_xact_lock($1)")
            .bind(CREATION_LOCK)
            .execute(&mut *tx)
            .await?;
        if let Some(key) = key {
            if let Some(known) = idempotency::known::<sqlx::Postgres>(&mut *tx, key, now).await? {
                return Ok(known);
            }
        }
        let stored = sqlx::query(
            "INSERT INTO sessions (id, created_at, updated_at, status, request, options, warnings,
                                   expires_at)
             SELECT $1, $2, $2, 'queued', $3, $4::json, $5::json, $6
             WHERE (SELECT COUNT(*) FROM sessions WHERE expires_at IS NULL OR expires_at > $7) < $8",
        )
        .bind(new.id)
        .bind(new.created_at)
        .bind(new.request)
        .bind(json_text(new.options)?)
        .bind(json_text(&new.warnings)?)
        .bind(new.expires_at)
        .bind(now)
        .bind(i64::try_from(capacity).unwrap_or(i64::MAX))
        .execute(&mut *tx)
        .await?
        .rows_affected()
            == 1;
        if !stored {
            return Ok(Inserted::Full);
        }
        if let Some(key) = key {
            sqlx::query(
                "INSERT INTO idempotency_keys (key, body_hash, session_id, created_at)
                 VALUES ($1, $2, $3, $4)
                 ON CONFLICT (key) DO UPDATE
                 SET body_hash = EXCLUDED.body_hash, session_id = EXCLUDED.session_id,
                     created_at = EXCLUDED.created_at",
            )
            .bind(key.key)
            .bind(key.body_hash)
            .bind(new.id)
            .bind(now)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(Inserted::New)
    }

    pub(super) async fn fetch(
        &self,
        id: &str,
        now: i64,
    ) -> Result<Option<StoredSession>, sqlx::Error> {
        sqlx::query_as::<_, StoredSession>(
            "SELECT id, created_at, status, request, options, warnings, progress, analysis,
                    results, step, failure, expires_at,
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
        sqlx::query("DELETE FROM sessions WHERE expires_at <= $1")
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
                          WHERE status = 'queued'
                             OR (status = 'computing' AND lease_until < clock_timestamp())
                          ORDER BY seq LIMIT 1
                          FOR UPDATE SKIP LOCKED)
             RETURNING id, request",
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

    /// One transaction per answer: PostgreSQL commits concurrent
    /// transactions together by itself, and a row lock is per session.
    pub(super) async fn record_answer(
        &self,
        answer: &RecordedAnswer,
    ) -> Result<Recorded, sqlx::Error> {
        let now = now_rfc3339();
        let mut tx = self.pool.begin().await?;
        // The row lock: whoever holds it is the only one appending to
        // this session until its commit. The count is a statement of its
        // own, after the lock: a statement sees what was committed when it
        // began, so a count in the locking statement would miss the
        // answer committed by the holder it waited for.
        let locked: Option<(i32,)> =
            sqlx::query_as("SELECT 1 FROM sessions WHERE id = $1 FOR UPDATE")
                .bind(&answer.session)
                .fetch_optional(&mut *tx)
                .await?;
        if locked.is_none() {
            return Ok(Recorded::Gone);
        }
        let (answered,): (i64,) =
            sqlx::query_as("SELECT COUNT(*) FROM answers WHERE session_id = $1")
                .bind(&answer.session)
                .fetch_one(&mut *tx)
                .await?;
        if answered != answer.position as i64 {
            return Ok(Recorded::Stale);
        }
        sqlx::query(
            "INSERT INTO answers (session_id, position, state, is_subgoal, answered_at)
             VALUES ($1, $2, $3, $4, $5)",
        )
        .bind(&answer.session)
        .bind(answer.position as i64)
        .bind(&answer.state)
        .bind(answer.is_subgoal)
        .bind(&now)
        .execute(&mut *tx)
        .await?;
        sqlx::query(
            "UPDATE sessions SET status = $2, step = $3::json, updated_at = $4,
                    analysis = COALESCE($5, analysis), expires_at = $6,
                    warnings = COALESCE($7::json, warnings)
             WHERE id = $1",
        )
        .bind(&answer.session)
        .bind(answer.status)
        .bind(json_text(&answer.step)?)
        .bind(&now)
        .bind(&answer.analysis)
        .bind(answer.expires_at)
        .bind(answer.warnings.as_ref().map(json_text).transpose()?)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(Recorded::Stored)
    }

    pub(super) async fn delete(&self, id: &str) -> Result<bool, sqlx::Error> {
        sqlx::query("DELETE FROM sessions WHERE id = $1")
            .bind(id)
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
