//! A change to an answer (`PUT` or `DELETE` of `…/answers/{state}`), the
//! same statements on both databases: the current answer is kept in the
//! history with the time it was replaced, the new one (if any) is added,
//! and a finished session's tallies are moved out before and back in after,
//! all in one transaction.

use sqlx::{Database, Encode, Executor, FromRow, IntoArguments, Type};

use super::columns::{JsonText, RowsAffected};
use super::error::StoreError;
use super::prepared_insert::json_text;
use super::records::{Recorded, RecordedAnswer};
use super::steps::StoredStep;
use super::tallies;
use crate::views::status::Status;

/// The session a change is about, read (and on PostgreSQL locked) first.
#[derive(Debug, FromRow)]
pub(super) struct ChangedSession {
    status: Status,
    step: Option<sqlx::types::Json<StoredStep>>,
    abandon_counted_at: Option<i64>,
    answer_count: i64,
    updated_at: String,
    scenario_id: Option<String>,
}

/// Records `change` in the caller's transaction, `session` being the
/// session's row read by `locked_row` (`$1` its id); what the store did.
pub(super) async fn record<DB>(
    tx: &mut DB::Connection,
    locked_row: &str,
    change: &RecordedAnswer,
    now: &str,
) -> Result<Recorded, StoreError>
where
    DB: Database,
    for<'e> &'e mut DB::Connection: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> &'q str: Encode<'q, DB> + Type<DB>,
    for<'q> Option<&'q str>: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'q> Option<i64>: Encode<'q, DB> + Type<DB>,
    for<'q> bool: Encode<'q, DB> + Type<DB>,
    for<'q> Option<bool>: Encode<'q, DB> + Type<DB>,
    for<'q> JsonText<'q>: Encode<'q, DB> + Type<DB>,
    for<'q> Option<JsonText<'q>>: Encode<'q, DB> + Type<DB>,
    for<'q> Status: Encode<'q, DB> + Type<DB>,
    DB::QueryResult: RowsAffected,
    for<'r> ChangedSession: FromRow<'r, DB::Row>,
    for<'r> (Option<bool>, Option<String>): FromRow<'r, DB::Row>,
{
    let session: Option<ChangedSession> = sqlx::query_as(locked_row)
        .bind(change.session.as_str())
        .fetch_optional(&mut *tx)
        .await?;
    let Some(session) = session else {
        return Ok(Recorded::Gone);
    };
    if session.abandon_counted_at.is_some() || session.answer_count != change.position as i64 {
        return Ok(Recorded::Stale);
    }
    let tallied = session.scenario_id.is_some();
    if tallied && session.status == Status::Finished {
        let kind = (session.step.as_ref()).and_then(|step| tallies::outcome_kind(&step.0));
        tallies::count_finish::<DB>(&mut *tx, &change.session, -1, kind.unwrap_or("")).await?;
    }
    // A changed answer answers the question its first one did.
    let replaced: Option<(Option<bool>, Option<String>)> = sqlx::query_as(
        "SELECT asked, asked_at FROM answers
         WHERE session_id = $1 AND state = $2 AND replaced_at IS NULL",
    )
    .bind(change.session.as_str())
    .bind(change.state.as_str())
    .fetch_optional(&mut *tx)
    .await?;
    sqlx::query(
        "UPDATE answers SET replaced_at = $3
         WHERE session_id = $1 AND state = $2 AND replaced_at IS NULL",
    )
    .bind(change.session.as_str())
    .bind(change.state.as_str())
    .bind(now)
    .execute(&mut *tx)
    .await?;
    if let Some(answer) = change.change.given() {
        let (asked, asked_at) = match replaced {
            Some((asked, asked_at)) => (asked.unwrap_or(true), asked_at),
            None => (change.asked, change.asked.then_some(session.updated_at)),
        };
        sqlx::query(
            "INSERT INTO answers (session_id, position, state, is_subgoal, answered_at, asked,
                                  asked_at, response_ms)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
        )
        .bind(change.session.as_str())
        .bind(change.position as i64)
        .bind(change.state.as_str())
        .bind(answer.is_subgoal())
        .bind(now)
        .bind(asked)
        .bind(asked_at.as_deref())
        .bind(change.response_ms)
        .execute(&mut *tx)
        .await?;
    }
    let step = json_text(&change.step)?;
    let warnings = change.warnings.as_ref().map(json_text).transpose()?;
    sqlx::query(
        "UPDATE sessions SET answer_count = answer_count + 1, status = $2, step = $3,
                updated_at = $4, analysis = COALESCE($5, analysis), expires_at = $6,
                warnings = COALESCE($7, warnings), abandons_at = $8,
                finished_at = CASE WHEN $2 = 'finished' THEN $4 END
         WHERE id = $1",
    )
    .bind(change.session.as_str())
    .bind(change.status)
    .bind(JsonText(&step))
    .bind(now)
    .bind(change.analysis.as_deref())
    .bind(change.expires_at)
    .bind(warnings.as_deref().map(JsonText))
    .bind(change.abandons_at)
    .execute(&mut *tx)
    .await?;
    if let (true, Some((_, kind))) = (tallied, change.tallied_finish()) {
        tallies::count_finish::<DB>(&mut *tx, &change.session, 1, kind).await?;
    }
    Ok(Recorded::Stored)
}
