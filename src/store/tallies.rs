//! The tallies of a scenario's sessions, by condition: what the stats of
//! the scenario body are made of (docs/api.md, Stats). Each change that
//! moves a figure moves its tally inside the change's own transaction: a
//! join counts a session, a finish adds the session's questions, answers,
//! outcome and response times, an abandonment counts itself, and a
//! deletion takes away what the session had added. Reading the stats then
//! reads a few rows per condition, however many sessions there are.
//!
//! A finish's figures are read from the rows it has just written (the
//! session and its answers), so the tallies count exactly what a recount
//! of the rows would; the statements are the same on both databases.

use super::error::StoreError;
use std::sync::LazyLock;

use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Type};

use super::steps::StoredStep;
use crate::views::policy::OutcomeView;
pub use crate::views::tallies::{CandidateTally, ConditionTally, QuestionTally, Tallies};

/// The width of the buckets the median is first looked for in, in
/// milliseconds.
pub const BUCKET_MS: i64 = 256;

/// Which of a session's answers were asked (answers stored before that was
/// recorded were all asked), of its current ones.
const ASKED: &str = "(a.asked IS NULL OR a.asked) AND a.replaced_at IS NULL";

/// The statements that add a finished session's figures, with `$1` the
/// session and `$2` the sign (`1` to add, `-1` to take away); the first
/// also takes `$3`, its outcome kind.
static FINISH_STATEMENTS: LazyLock<[String; 5]> = LazyLock::new(|| {
    [
        format!(
            "INSERT INTO scenario_tallies (scenario_id, condition, finished, questions,
                                           question_squares, achievable, infeasible,
                                           response_times)
             SELECT s.scenario_id, COALESCE(s.condition, 'default'), $2, $2 * q.n, $2 * q.n * q.n,
                    CASE WHEN $3 = 'achievable' THEN $2 ELSE 0 END,
                    CASE WHEN $3 = 'infeasible' THEN $2 ELSE 0 END,
                    $2 * q.timed
             FROM sessions s,
                  (SELECT COUNT(*) AS n, COUNT(a.response_ms) AS timed FROM answers a
                   WHERE a.session_id = $1 AND {ASKED}) q
             WHERE s.id = $1 AND s.scenario_id IS NOT NULL
             ON CONFLICT (scenario_id, condition) DO UPDATE SET
                 finished = scenario_tallies.finished + excluded.finished,
                 questions = scenario_tallies.questions + excluded.questions,
                 question_squares = scenario_tallies.question_squares + excluded.question_squares,
                 achievable = scenario_tallies.achievable + excluded.achievable,
                 infeasible = scenario_tallies.infeasible + excluded.infeasible,
                 response_times = scenario_tallies.response_times + excluded.response_times"
        ),
        format!(
            "INSERT INTO question_tallies (scenario_id, condition, questions, sessions)
             SELECT s.scenario_id, COALESCE(s.condition, 'default'),
                    (SELECT COUNT(*) FROM answers a WHERE a.session_id = $1 AND {ASKED}), $2
             FROM sessions s
             WHERE s.id = $1 AND s.scenario_id IS NOT NULL
             ON CONFLICT (scenario_id, condition, questions) DO UPDATE SET
                 sessions = question_tallies.sessions + excluded.sessions"
        ),
        format!(
            "INSERT INTO candidate_tallies (scenario_id, condition, state, asked, confirmed, denied)
             SELECT s.scenario_id, COALESCE(s.condition, 'default'), a.state,
                    $2 * SUM(CASE WHEN {ASKED} THEN 1 ELSE 0 END),
                    $2 * SUM(CASE WHEN a.is_subgoal THEN 1 ELSE 0 END),
                    $2 * SUM(CASE WHEN NOT a.is_subgoal THEN 1 ELSE 0 END)
             FROM answers a JOIN sessions s ON s.id = a.session_id
             WHERE a.session_id = $1 AND s.scenario_id IS NOT NULL AND a.replaced_at IS NULL
             GROUP BY s.scenario_id, s.condition, a.state
             ON CONFLICT (scenario_id, condition, state) DO UPDATE SET
                 asked = candidate_tallies.asked + excluded.asked,
                 confirmed = candidate_tallies.confirmed + excluded.confirmed,
                 denied = candidate_tallies.denied + excluded.denied"
        ),
        format!(
            "INSERT INTO response_time_tallies (scenario_id, condition, ms, n)
             SELECT s.scenario_id, COALESCE(s.condition, 'default'), a.response_ms, $2 * COUNT(*)
             FROM answers a JOIN sessions s ON s.id = a.session_id
             WHERE a.session_id = $1 AND s.scenario_id IS NOT NULL AND {ASKED}
               AND a.response_ms IS NOT NULL
             GROUP BY s.scenario_id, s.condition, a.response_ms
             ON CONFLICT (scenario_id, condition, ms) DO UPDATE SET
                 n = response_time_tallies.n + excluded.n"
        ),
        format!(
            "INSERT INTO response_time_buckets (scenario_id, condition, bucket, n)
             SELECT s.scenario_id, COALESCE(s.condition, 'default'), a.response_ms / {BUCKET_MS},
                    $2 * COUNT(*)
             FROM answers a JOIN sessions s ON s.id = a.session_id
             WHERE a.session_id = $1 AND s.scenario_id IS NOT NULL AND {ASKED}
               AND a.response_ms IS NOT NULL
             GROUP BY s.scenario_id, s.condition, a.response_ms / {BUCKET_MS}
             ON CONFLICT (scenario_id, condition, bucket) DO UPDATE SET
                 n = response_time_buckets.n + excluded.n"
        ),
    ]
});

/// Moves the `sessions` or `abandoned` tally of a scenario's condition by
/// `by`.
fn count_statement(column: &str) -> String {
    format!(
        "INSERT INTO scenario_tallies (scenario_id, condition, {column}) VALUES ($1, $2, $3)
         ON CONFLICT (scenario_id, condition) DO UPDATE SET
             {column} = scenario_tallies.{column} + excluded.{column}"
    )
}

/// The kind (`achievable` or `infeasible`) of a finished step.
pub(super) fn outcome_kind(step: &StoredStep) -> Option<&'static str> {
    match step {
        StoredStep::Record(record) => record.ending().map(|(kind, _)| kind),
        StoredStep::View(view) => match view.outcome.as_ref()? {
            OutcomeView::Achievable { .. } => Some("achievable"),
            OutcomeView::Infeasible { .. } => Some("infeasible"),
        },
    }
}

/// Counts a new session of scenario `scenario`'s `condition`.
pub(super) async fn count_join<DB>(
    connection: &mut DB::Connection,
    scenario: &str,
    condition: &str,
) -> Result<(), StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
{
    move_count::<DB>(connection, "sessions", scenario, condition, 1).await
}

/// Counts `count` sessions of scenario `scenario`'s `condition` as
/// abandoned.
pub(super) async fn count_abandoned<DB>(
    connection: &mut DB::Connection,
    scenario: &str,
    condition: &str,
    count: i64,
) -> Result<(), StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
{
    move_count::<DB>(connection, "abandoned", scenario, condition, count).await
}

async fn move_count<DB>(
    connection: &mut DB::Connection,
    column: &str,
    scenario: &str,
    condition: &str,
    by: i64,
) -> Result<(), StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
{
    sqlx::query(&count_statement(column))
        .bind(scenario)
        .bind(condition)
        .bind(by)
        .execute(&mut *connection)
        .await?;
    Ok(())
}

/// Adds (`sign` 1) or takes away (`sign` -1) the figures of finished
/// session `session`, as its rows hold them now, with its outcome `kind`.
/// A session of no scenario tallies nothing.
pub(super) async fn count_finish<DB>(
    connection: &mut DB::Connection,
    session: &str,
    sign: i64,
    kind: &str,
) -> Result<(), StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
{
    for (i, statement) in FINISH_STATEMENTS.iter().enumerate() {
        let query = sqlx::query(statement).bind(session).bind(sign);
        let query = if i == 0 { query.bind(kind) } else { query };
        query.execute(&mut *connection).await?;
    }
    Ok(())
}

/// What a session about to be deleted had added to its scenario's
/// tallies.
#[derive(Debug, Clone, FromRow)]
pub struct DeletedRow {
    /// Its scenario (none: a session of its own, which tallies nothing).
    pub scenario_id: Option<String>,
    /// Its condition (none in rows stored before conditions).
    pub condition: Option<String>,
    /// Its status as stored.
    pub status: crate::views::status::Status,
    /// Its step, for a finished session's outcome.
    pub step: Option<sqlx::types::Json<StoredStep>>,
    /// When the sweep counted it abandoned.
    pub abandon_counted_at: Option<i64>,
}

/// Takes away what the session `row` (about to be deleted, with its
/// answers still stored) had added to its scenario's tallies.
pub(super) async fn uncount<DB>(
    connection: &mut DB::Connection,
    id: &str,
    row: &DeletedRow,
) -> Result<(), StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
{
    use crate::views::status::Status;
    let Some(scenario) = row.scenario_id.as_deref() else {
        return Ok(());
    };
    let condition = row.condition.as_deref().unwrap_or("default");
    move_count::<DB>(&mut *connection, "sessions", scenario, condition, -1).await?;
    match row.status {
        Status::Finished => {
            let kind = (row.step.as_ref()).and_then(|step| outcome_kind(&step.0));
            count_finish::<DB>(connection, id, -1, kind.unwrap_or("")).await
        }
        _ if row.abandon_counted_at.is_some() => {
            move_count::<DB>(connection, "abandoned", scenario, condition, -1).await
        }
        _ => Ok(()),
    }
}

/// Reads scenario `scenario`'s tallies inside the caller's read
/// transaction; `now` decides which sessions are past their time.
pub(super) async fn read<DB>(
    connection: &mut DB::Connection,
    scenario: &str,
    now: i64,
) -> Result<Tallies, StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'r> ConditionTally: FromRow<'r, DB::Row>,
    for<'r> CandidateTally: FromRow<'r, DB::Row>,
    for<'r> QuestionTally: FromRow<'r, DB::Row>,
    for<'r> (String, i64): FromRow<'r, DB::Row>,
    for<'r> (i64, i64): FromRow<'r, DB::Row>,
{
    let mut conditions: Vec<ConditionTally> = sqlx::query_as(
        "SELECT condition, sessions, finished, abandoned, questions, question_squares,
                achievable, infeasible, response_times
         FROM scenario_tallies WHERE scenario_id = $1 ORDER BY condition",
    )
    .bind(scenario)
    .fetch_all(&mut *connection)
    .await?;
    // The sweep counts sessions abandoned a little after their time; until
    // then they are counted here, from their index.
    let pending: Vec<(String, i64)> = sqlx::query_as(
        "SELECT COALESCE(condition, 'default'), COUNT(*) FROM sessions
         WHERE scenario_id = $1 AND status = 'awaiting_answer' AND abandons_at <= $2
           AND abandon_counted_at IS NULL
         GROUP BY COALESCE(condition, 'default')",
    )
    .bind(scenario)
    .bind(now)
    .fetch_all(&mut *connection)
    .await?;
    for (condition, count) in pending {
        if let Some(tally) = conditions.iter_mut().find(|t| t.condition == condition) {
            tally.abandoned += count;
        }
    }
    let questions = sqlx::query_as(
        "SELECT condition, questions, sessions FROM question_tallies
         WHERE scenario_id = $1 AND sessions <> 0 ORDER BY condition, questions",
    )
    .bind(scenario)
    .fetch_all(&mut *connection)
    .await?;
    let candidates = sqlx::query_as(
        "SELECT condition, state, asked, confirmed, denied FROM candidate_tallies
         WHERE scenario_id = $1 ORDER BY condition, state",
    )
    .bind(scenario)
    .fetch_all(&mut *connection)
    .await?;
    let mut medians = Vec::new();
    for tally in conditions.iter().filter(|t| t.response_times > 0) {
        let median =
            median::<DB>(connection, scenario, &tally.condition, tally.response_times).await?;
        if let Some(median) = median {
            medians.push((tally.condition.clone(), median));
        }
    }
    Ok(Tallies {
        conditions,
        questions,
        candidates,
        medians,
    })
}

/// The median of the `count` response times of a condition: the middle
/// value, or the mean of the middle two.
async fn median<DB>(
    connection: &mut DB::Connection,
    scenario: &str,
    condition: &str,
    count: i64,
) -> Result<Option<f64>, StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'r> (i64, i64): FromRow<'r, DB::Row>,
{
    // The middle ranks, from 1: the buckets that hold them, with how many
    // values come before each; then the values in those buckets. The
    // database sums the counts in order, and an entry holds a rank when
    // the sum reaches it there and not before.
    let ranks = [(count + 1) / 2, count / 2 + 1];
    let buckets: Vec<(i64, i64)> = sqlx::query_as(
        "SELECT bucket, CAST(reached - n AS BIGINT) FROM (
             SELECT bucket, n, SUM(n) OVER (ORDER BY bucket) AS reached
             FROM response_time_buckets
             WHERE scenario_id = $1 AND condition = $2 AND n <> 0) AS counted
         WHERE (reached >= $3 AND reached - n < $3) OR (reached >= $4 AND reached - n < $4)",
    )
    .bind(scenario)
    .bind(condition)
    .bind(ranks[0])
    .bind(ranks[1])
    .fetch_all(&mut *connection)
    .await?;
    let mut values = Vec::with_capacity(2);
    for rank in ranks {
        // Of the buckets returned, the one that holds this rank is the
        // last to begin before it.
        let held = (buckets.iter()).filter(|&&(_, before)| before < rank);
        let Some(&(bucket, before)) = held.max_by_key(|&&(_, before)| before) else {
            return Ok(None);
        };
        let value: Option<(i64, i64)> = sqlx::query_as(
            "SELECT ms, n FROM (
                 SELECT ms, n, SUM(n) OVER (ORDER BY ms) AS reached FROM response_time_tallies
                 WHERE scenario_id = $1 AND condition = $2 AND ms >= $3 AND ms < $4
                   AND n <> 0) AS counted
             WHERE reached >= $5 AND reached - n < $5",
        )
        .bind(scenario)
        .bind(condition)
        .bind(bucket * BUCKET_MS)
        .bind((bucket + 1) * BUCKET_MS)
        .bind(rank - before)
        .fetch_optional(&mut *connection)
        .await?;
        match value {
            Some((ms, _)) => values.push(ms as f64),
            None => return Ok(None),
        }
    }
    Ok(Some((values[0] + values[1]) / 2.0))
}
