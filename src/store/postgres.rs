//! Sessions in PostgreSQL, shared by any number of processes (README, "Several processes").
//!
//! - A worker claims the oldest queued session, or one whose lease ran
//!   out, with `FOR UPDATE SKIP LOCKED`, and holds it under a lease (the
//!   database's clock) that it renews while it computes; it stores the
//!   result only while it still holds the lease.
//! - An answer takes the session's row lock in the statement that stores
//!   it, and is stored only at the position it was decided for (the count
//!   of answers in the session's row), so answers to one session are
//!   applied one at a time across processes.
//! - A trigger announces every change on the channel `implicit_goals`;
//!   [`ChangeFeed`] listens, so waits in every process wake.
//!
//! JSON columns are `json` and written from text (`$n::json`): `jsonb`
//! would reorder the keys of the bodies we give back.

use super::error::{retrying_conflicts, StoreError};
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use sqlx::postgres::{PgConnectOptions, PgListener, PgPool, PgPoolOptions};

use super::group_commit::Queue;
use super::idempotency::IdempotencyKey;
use super::migrations;
use super::prepared_insert::{json_text, PreparedInsert};
use super::records::{
    Change, Computed, Inserted, Job, NewSession, Recorded, RecordedAnswer, StoredSession,
    StudyRecord, StudyStatuses, TallyKey,
};
use super::tables::{Tables, POSTGRES_DIALECT};
use super::tallies;
use crate::clock::{now_millis, now_rfc3339};
use crate::views::status::Progress;
use implicit_goals_core::strategy::knowledge::Answer;

/// The channel the trigger of migration 0001 announces changes on.
const CHANNEL: &str = "implicit_goals";

/// How long a request waits for a connection before it is a `503`.
const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(5);

/// Connections a process keeps: one for its change feed, and twice its
/// cores for queries (4 to 16). More statements at once than the cores
/// can run only take turns on them, each turn a switch between the
/// database's processes; on two cores, 16 query connections answered 10 %
/// fewer answers per second than 4 (BENCHMARKS.md, "Several processes").
fn connections() -> u32 {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    1 + u32::try_from(2 * cores).unwrap_or(u32::MAX).clamp(4, 16)
}

/// The PostgreSQL store.
#[derive(Debug, Clone)]
pub struct PgStore {
    pool: PgPool,
    /// The statements both databases share, on this pool.
    pub(super) tables: Tables<sqlx::Postgres>,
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
    pub async fn connect(url: &str, lease: Duration) -> Result<PgStore, StoreError> {
        let connect = PgConnectOptions::from_str(url)?
            .application_name("implicit-goals")
            // Every statement here finds its rows by key, so one plan
            // serves any parameters: without this, the append of a batch
            // of answers is planned again at each execution, which costs
            // more than running it.
            .options([("plan_cache_mode", "force_generic_plan")]);
        let pool = PgPoolOptions::new()
            .max_connections(connections())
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
            tables: Tables::new(pool.clone(), None, POSTGRES_DIALECT),
            pool,
            owner: uuid::Uuid::new_v4().to_string(),
            lease_ms: i64::try_from(lease.as_millis()).unwrap_or(i64::MAX).max(1),
            committing_answers: Default::default(),
            answers: Queue::new("an answer"),
            committing_inserts: Default::default(),
            inserts: Queue::new("an insert"),
        })
    }

    /// Group-committed ([`Queue::commit`]): one transaction takes the
    /// creation lock once for the sessions that came together, and checks
    /// each in turn.
    pub(super) async fn insert(
        &self,
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Inserted, StoreError> {
        let row = PreparedInsert::of(new, capacity, key)?;
        let tables = self.tables.clone();
        self.inserts
            .commit(row, &self.committing_inserts, move |rows| {
                let tables = tables.clone();
                async move { retrying_conflicts(|| tables.insert_rows(&rows)).await }
            })
            .await
    }

    pub(super) async fn fetch(
        &self,
        id: &str,
        now: i64,
    ) -> Result<Option<StoredSession>, StoreError> {
        sqlx::query_as::<_, StoredSession>(
            "SELECT id, created_at, status, request, options, warnings, progress, analysis,
                    results, step, failure, expires_at, kind, scenario_id, prior_version, name,
                    participant, abandons_at, abandon_after, closed_at, condition, answer_count,
                    -- Every answer may have been withdrawn: no row is no answer.
                    CASE WHEN answer_count = 0 THEN '[]'
                         ELSE COALESCE((SELECT json_agg(json_build_array(state, is_subgoal)
                                                        ORDER BY position)
                                        FROM answers
                                        WHERE session_id = sessions.id AND replaced_at IS NULL)::text,
                                       '[]')
                    END AS answers
             FROM sessions WHERE id = $1 AND (expires_at IS NULL OR expires_at > $2)",
        )
        .bind(id)
        .bind(now)
        .fetch_optional(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    /// Claims the oldest claimable session. Queued sessions and expired
    /// leases are each found by a walk of the status index in queue order,
    /// so that a claim takes the same time however many sessions are
    /// stored (one condition with both would be a scan of the table).
    pub(super) async fn claim(&self) -> Result<Option<Job>, StoreError> {
        sqlx::query_as::<_, Job>(
            "UPDATE sessions
             SET status = 'computing', attempts = attempts + 1, updated_at = $1,
                 lease_owner = $2, lease_until = clock_timestamp() + $3 * interval '1 millisecond'
             WHERE seq = LEAST((SELECT seq FROM sessions
                                WHERE status = 'queued' AND scenario_id IS NULL
                                ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED),
                               (SELECT seq FROM sessions
                                WHERE status = 'computing' AND lease_until < clock_timestamp()
                                ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED))
             RETURNING id, request, kind",
        )
        .bind(now_rfc3339())
        .bind(&self.owner)
        .bind(self.lease_ms)
        .fetch_optional(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    pub(super) async fn renew(
        &self,
        id: &str,
        progress: Option<Progress>,
    ) -> Result<bool, StoreError> {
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
        .map_err(StoreError::from)
        .map(|r| r.rows_affected() == 1)
    }

    pub(super) async fn requeue(&self, id: &str) -> Result<(), StoreError> {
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
        .map_err(StoreError::from)
        .map(|_| ())
    }

    pub(super) async fn complete(&self, id: &str, computed: &Computed) -> Result<bool, StoreError> {
        sqlx::query(
            "UPDATE sessions SET status = $3, progress = $4::json, analysis = $5,
                    step = $6::json, warnings = $7::json, updated_at = $8,
                    lease_owner = NULL, lease_until = NULL
             WHERE id = $1 AND status = 'computing' AND lease_owner = $2",
        )
        .bind(id)
        .bind(&self.owner)
        .bind(computed.status)
        .bind(json_text(&computed.progress)?)
        .bind(&computed.analysis)
        .bind(json_text(&computed.step)?)
        .bind(json_text(&computed.warnings)?)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await
        .map_err(StoreError::from)
        .map(|r| r.rows_affected() == 1)
    }

    pub(super) async fn fail(
        &self,
        id: &str,
        reason: &str,
        progress: Option<Progress>,
    ) -> Result<bool, StoreError> {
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
        .map_err(StoreError::from)
        .map(|r| r.rows_affected() == 1)
    }

    /// Appends an answer at its position, under the session's row lock,
    /// and stores the step it leads to; once this returns
    /// `Ok(Recorded::Stored)` the answer is durable.
    ///
    /// Group-committed ([`Queue::commit`]): each answer of a batch is
    /// checked at its position as if alone (a stale or gone one stores
    /// nothing and the others go on).
    pub(super) async fn record_answer(
        &self,
        answer: RecordedAnswer,
    ) -> Result<Recorded, StoreError> {
        let store = self.clone();
        self.answers
            .commit(answer, &self.committing_answers, move |answers| {
                let store = store.clone();
                async move { retrying_conflicts(|| store.store_answers(&answers)).await }
            })
            .await
    }

    /// Stores `answers` in one statement whatever their number (see
    /// [`append_round`]), which commits by itself. The session locks of
    /// this process leave one answer per session in a batch; should one
    /// hold several, they take a statement each, in the order they came,
    /// in one transaction.
    async fn store_answers(
        &self,
        answers: &[Arc<RecordedAnswer>],
    ) -> Result<Vec<Recorded>, StoreError> {
        let now = now_rfc3339();
        let rounds = rounds_of(answers);
        let mut results = vec![Recorded::Gone; answers.len()];
        let tallied = answers.iter().any(|a| a.tallied_finish().is_some());
        if let ([round], false) = (&rounds[..], tallied) {
            append_round(&self.pool, answers, round, &now, &mut results).await?;
            return Ok(results);
        }
        let mut tx = self.pool.begin().await?;
        for round in &rounds {
            append_round(&mut *tx, answers, round, &now, &mut results).await?;
        }
        // In the order of their tallies' rows, which every transaction
        // takes in that order: two that finish sessions of two conditions
        // do not wait on each other in a cycle.
        let mut finishes: Vec<(&TallyKey, &str, &str)> = (answers.iter().zip(&results))
            .filter(|(_, result)| **result == Recorded::Stored)
            .filter_map(|(a, _)| {
                a.tallied_finish()
                    .map(|(key, kind)| (key, a.session.as_str(), kind))
            })
            .collect();
        finishes.sort();
        for (_, session, kind) in finishes {
            tallies::count_finish::<sqlx::Postgres>(&mut tx, session, 1, kind).await?;
        }
        tx.commit().await?;
        Ok(results)
    }

    pub(super) async fn study_sessions(
        &self,
        scenario: &str,
        statuses: StudyStatuses,
        after: i64,
        limit: i64,
    ) -> Result<Vec<StudyRecord>, StoreError> {
        sqlx::query_as::<_, StudyRecord>(
            "SELECT seq, id, status, created_at, finished_at, prior_version, name, condition, step,
                    participant, attributes, consented_at, abandons_at,
                    COALESCE((SELECT json_agg(json_build_array(state, is_subgoal, answered_at,
                                                               asked, asked_at, response_ms,
                                                               replaced_at)
                                              ORDER BY position)
                              FROM answers WHERE session_id = sessions.id)::text, '[]') AS answers
             FROM sessions
             WHERE scenario_id = $1 AND seq > $2
               AND CASE $4::bigint WHEN 0 THEN status = 'finished'
                           WHEN 1 THEN status = 'finished'
                                OR (status = 'awaiting_answer' AND abandons_at <= $5)
                           ELSE TRUE END
             ORDER BY seq LIMIT $3",
        )
        .bind(scenario)
        .bind(after)
        .bind(limit)
        .bind(statuses.code())
        .bind(now_millis())
        .fetch_all(&self.pool)
        .await
        .map_err(StoreError::from)
    }

    pub(super) async fn changes(&self) -> Result<ChangeFeed, StoreError> {
        let mut listener = PgListener::connect_with(&self.pool).await?;
        listener.listen(CHANNEL).await?;
        Ok(ChangeFeed { listener })
    }

    pub(super) async fn close(&self) {
        self.pool.close().await;
    }
}

/// The indices of `answers` in rounds of distinct sessions, each in the
/// order they came, and within a round in session order: rows locked in
/// the same order by two processes' statements do not wait on each other
/// in a cycle. (If a plan locks them otherwise and they do, PostgreSQL
/// ends one transaction, and its answers are committed one at a time.)
fn rounds_of(answers: &[Arc<RecordedAnswer>]) -> Vec<Vec<usize>> {
    let mut rounds: Vec<Vec<usize>> = Vec::new();
    let mut sessions: Vec<std::collections::HashSet<&str>> = Vec::new();
    for (i, answer) in answers.iter().enumerate() {
        let free = sessions
            .iter_mut()
            .position(|s| !s.contains(answer.session.as_str()));
        let round = free.unwrap_or_else(|| {
            rounds.push(Vec::new());
            sessions.push(Default::default());
            rounds.len() - 1
        });
        sessions[round].insert(&answer.session);
        rounds[round].push(i);
    }
    for round in &mut rounds {
        round.sort_by(|&a, &b| answers[a].session.cmp(&answers[b].session));
    }
    rounds
}

/// Appends the answers of `round` (indices into `answers`, to distinct
/// sessions) in one statement, and sets what each came to in `results`:
/// each is stored, with the step it leads to, only where its session
/// still has as many answers as its position.
///
/// The update takes each session's row lock; after waiting for another
/// transaction that held one, it checks the count on the row that
/// transaction committed, so an answer decided on an older session (or
/// one the sweep has marked abandoned since) is [`Recorded::Stale`], never
/// stored twice at one position. A session the statement does not see is
/// [`Recorded::Gone`].
async fn append_round<'e, E: sqlx::PgExecutor<'e>>(
    executor: E,
    answers: &[Arc<RecordedAnswer>],
    round: &[usize],
    now: &str,
    results: &mut [Recorded],
) -> Result<(), StoreError> {
    let round_answers: Vec<&RecordedAnswer> = round.iter().map(|&i| &*answers[i]).collect();
    let texts = |f: fn(&RecordedAnswer) -> &str| -> Vec<&str> {
        round_answers.iter().map(|a| f(a)).collect()
    };
    let steps = round_answers
        .iter()
        .map(|a| json_text(&a.step))
        .collect::<Result<Vec<_>, _>>()?;
    let warnings = round_answers
        .iter()
        .map(|a| a.warnings.as_ref().map(json_text).transpose())
        .collect::<Result<Vec<_>, _>>()?;
    let outcomes: Vec<(bool, bool)> = sqlx::query_as(
        "WITH given AS (
             SELECT * FROM unnest($1::text[], $2::bigint[], $3::text[], $4::boolean[],
                                  $5::boolean[], $6::text[], $7::text[], $8::text[],
                                  $9::bigint[], $10::text[], $12::bigint[], $13::bigint[])
                 WITH ORDINALITY
                 AS g(session_id, position, state, is_subgoal, asked, status, step,
                      analysis, expires_at, warnings, abandons_at, response_ms, n)
         ),
         -- Read in the statement's snapshot, before the update: when the
         -- session last changed, which is when an asked question was shown.
         shown AS (
             SELECT sessions.id, sessions.updated_at FROM sessions JOIN given
             ON sessions.id = given.session_id
         ),
         stepped AS (
             UPDATE sessions SET answer_count = given.position + 1,
                    status = given.status, step = given.step::json,
                    updated_at = $11, analysis = COALESCE(given.analysis, sessions.analysis),
                    expires_at = given.expires_at,
                    warnings = COALESCE(given.warnings::json, sessions.warnings),
                    abandons_at = given.abandons_at,
                    finished_at = CASE WHEN given.status = 'finished' THEN $11
                                       ELSE sessions.finished_at END
             FROM given
             WHERE sessions.id = given.session_id AND sessions.answer_count = given.position
               AND sessions.abandon_counted_at IS NULL
             RETURNING sessions.id
         ),
         appended AS (
             INSERT INTO answers (session_id, position, state, is_subgoal, answered_at, asked,
                                  asked_at, response_ms)
             SELECT given.session_id, position, state, is_subgoal, $11, asked,
                    CASE WHEN asked THEN shown.updated_at END, response_ms
             FROM given JOIN stepped ON stepped.id = given.session_id
                  JOIN shown ON shown.id = given.session_id
         )
         SELECT EXISTS (SELECT 1 FROM stepped WHERE stepped.id = given.session_id),
                EXISTS (SELECT 1 FROM sessions WHERE sessions.id = given.session_id)
         FROM given ORDER BY n",
    )
    .bind(texts(|a| &a.session))
    .bind(
        round_answers
            .iter()
            .map(|a| a.position as i64)
            .collect::<Vec<_>>(),
    )
    .bind(texts(|a| &a.state))
    .bind(
        round_answers
            .iter()
            .map(|a| a.change.given().and_then(Answer::is_subgoal))
            .collect::<Vec<_>>(),
    )
    .bind(round_answers.iter().map(|a| a.asked).collect::<Vec<_>>())
    .bind(texts(|a| a.status.as_str()))
    .bind(steps)
    .bind(
        round_answers
            .iter()
            .map(|a| a.analysis.as_deref())
            .collect::<Vec<_>>(),
    )
    .bind(
        round_answers
            .iter()
            .map(|a| a.expires_at)
            .collect::<Vec<_>>(),
    )
    .bind(warnings)
    .bind(now)
    .bind(
        round_answers
            .iter()
            .map(|a| a.abandons_at)
            .collect::<Vec<_>>(),
    )
    .bind(
        round_answers
            .iter()
            .map(|a| a.response_ms)
            .collect::<Vec<_>>(),
    )
    .fetch_all(executor)
    .await?;
    if outcomes.len() != round.len() {
        return Err(StoreError::Miscounted(
            "an append answered for another number of answers",
        ));
    }
    for (&i, (stored, present)) in round.iter().zip(outcomes) {
        results[i] = match (stored, present) {
            (true, _) => Recorded::Stored,
            (false, true) => Recorded::Stale,
            (false, false) => Recorded::Gone,
        };
    }
    Ok(())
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
