//! The study data of a scenario: its finished sessions, oldest first, in
//! pages with a cursor.

use super::scenario_row::load_scenario;
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::FinishedRow;
use crate::views::scenario::{study_row, StudyRow};

/// The most sessions a page holds.
pub const MAX_PAGE: i64 = 1000;

/// Rows read from the store at a time when all of them are needed.
const BATCH: i64 = 5000;

/// One page of study data.
pub struct StudyPage {
    /// Its sessions, oldest first.
    pub rows: Vec<StudyRow>,
    /// The cursor of the next page, when this one is full.
    pub next: Option<String>,
}

/// The finished sessions of scenario `id` after `after` (a cursor from an
/// earlier page; none: from the first), at most `limit` (1..=1000).
pub async fn study_page(
    state: &AppState,
    id: &str,
    after: Option<&str>,
    limit: i64,
) -> Result<StudyPage, Problem> {
    load_scenario(state, id).await?;
    let after = match after {
        None => 0,
        Some(cursor) => (cursor.parse::<i64>().ok().filter(|&c| c >= 0)).ok_or_else(|| {
            Problem::bad_request(format!(
                "after must be the cursor of a page's Link header, got {cursor:?}"
            ))
        })?,
    };
    let found = state.store.finished_sessions(id, after, limit).await?;
    let next = (found.len() as i64 == limit)
        .then(|| found.last().map(|row| row.seq.to_string()))
        .flatten();
    let rows = found.into_iter().map(row_of).collect::<Result<_, _>>()?;
    Ok(StudyPage { rows, next })
}

/// Every finished session of scenario `id`, oldest first.
pub(super) async fn all_finished(state: &AppState, id: &str) -> Result<Vec<StudyRow>, Problem> {
    let mut rows = Vec::new();
    let mut after = 0;
    loop {
        let batch = state.store.finished_sessions(id, after, BATCH).await?;
        let full = batch.len() as i64 == BATCH;
        if let Some(last) = batch.last() {
            after = last.seq;
        }
        for row in batch {
            rows.push(row_of(row)?);
        }
        if !full {
            return Ok(rows);
        }
    }
}

fn row_of(row: FinishedRow) -> Result<StudyRow, Problem> {
    let answers = row.timed_answers()?;
    Ok(study_row(
        row.id,
        row.created_at,
        row.finished_at,
        row.prior_version,
        answers,
        row.step.as_ref().map(|s| &s.0),
    ))
}
