//! The study data of a scenario: its sessions, oldest first, in pages with
//! a cursor; participant ids as given, pseudonymised or left out.

use super::ids::SessionId;
use std::sync::Arc;

use super::scenario_row::load_scenario;
use super::versions::version_planner;
use super::words::ending;
use crate::clock::now_millis;
use crate::conditions::DEFAULT_CONDITION;
use crate::keys;
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::records::{StudyRecord, StudyStatuses};
use crate::views::lexicon::Lexicon;
use crate::views::status::Status;
use crate::views::study::StudyRow;
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::knowledge::Answer;

/// The most sessions a page holds.
pub const MAX_PAGE: i64 = 1000;

/// Rows read from the store at a time when all of them are needed.
const BATCH: i64 = 5000;

/// How participant ids are published.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Participants {
    /// As the participants gave them.
    AsGiven,
    /// As the hex HMAC-SHA-256 of each under the scenario's secret.
    Pseudonymised,
    /// Not at all.
    Omit,
}

/// One page of study data.
pub struct StudyPage {
    /// Its sessions, oldest first.
    pub rows: Vec<StudyRow>,
    /// The cursor of the next page, when this one is full.
    pub next: Option<String>,
    /// Each candidate's label, by id, for rows by answer.
    pub labels: Vec<(String, String)>,
}

/// The sessions of scenario `id` of `statuses` after `after` (a cursor
/// from an earlier page; none: from the first), at most `limit`
/// (1..=1000), with participant ids as `participants` says.
pub async fn study_page(
    state: &AppState,
    id: &SessionId,
    after: Option<&str>,
    limit: i64,
    statuses: StudyStatuses,
    participants: Participants,
) -> Result<StudyPage, Problem> {
    let id = id.as_str();
    let scenario = load_scenario(state, id).await?;
    let after = match after {
        None => 0,
        Some(cursor) => (cursor.parse::<i64>().ok().filter(|&c| c >= 0)).ok_or_else(|| {
            Problem::bad_request(format!(
                "after must be the cursor of a page's Link header, got {cursor:?}"
            ))
        })?,
    };
    let secret = match participants {
        Participants::Pseudonymised => (state.store.scenario_keys(id).await?)
            .and_then(|k| k.secret)
            // A scenario stored before it had a secret publishes no ids.
            .map_or(Publish::Omit, Publish::Pseudonyms),
        Participants::AsGiven => Publish::AsGiven,
        Participants::Omit => Publish::Omit,
    };
    let code = stored_scenario_settings(&scenario.request)
        .participation
        .completion
        .and_then(|c| c.code);
    let found = state
        .store
        .study_sessions(id, statuses, after, limit)
        .await?;
    let next = (found.len() as i64 == limit)
        .then(|| found.last().map(|row| row.seq.to_string()))
        .flatten();
    let computed = matches!(scenario.status, Status::AwaitingAnswer | Status::Finished);
    let words = match computed {
        true => Some(scenario_words(state, id).await?),
        false => None,
    };
    let rows = (found.into_iter())
        .map(|row| row_of(row, &secret, code.as_deref(), words.as_deref()))
        .collect::<Result<_, _>>()?;
    let labels = (words.iter())
        .flat_map(|w| w.results().candidates.iter())
        .map(|c| (c.state.clone(), c.label.clone()))
        .collect();
    Ok(StudyPage { rows, next, labels })
}

/// The words of scenario `id`'s sessions: every condition's and version's
/// are its first condition's declared one's (the same task and candidates).
async fn scenario_words(state: &AppState, id: &str) -> Result<Arc<Lexicon>, Problem> {
    let row = load_scenario(state, id).await?;
    let first = stored_scenario_settings(&row.request).conditions.names();
    Ok((version_planner(state, id, &first[0], 0).await?)
        .planner
        .words
        .clone())
}

/// Every finished session of scenario `id`, oldest first (for stats and
/// fits: without participant ids).
pub(super) async fn all_finished(state: &AppState, id: &str) -> Result<Vec<StudyRow>, Problem> {
    let mut rows = Vec::new();
    let mut after = 0;
    loop {
        let batch = (state.store)
            .study_sessions(id, StudyStatuses::Finished, after, BATCH)
            .await?;
        let full = batch.len() as i64 == BATCH;
        if let Some(last) = batch.last() {
            after = last.seq;
        }
        // A finished session's scenario is computed.
        let words = match batch.is_empty() {
            true => None,
            false => Some(scenario_words(state, id).await?),
        };
        for row in batch {
            rows.push(row_of(row, &Publish::Omit, None, words.as_deref())?);
        }
        if !full {
            return Ok(rows);
        }
    }
}

/// The answers of every finished session of scenario `id`, oldest first,
/// each as (confirmed, denied) over candidates `ids`.
pub(super) async fn finished_answers(
    state: &AppState,
    id: &str,
    ids: &[String],
) -> Result<Vec<(CandidateSet, CandidateSet)>, Problem> {
    let rows = all_finished(state, id).await?;
    Ok(rows
        .iter()
        .map(|row| {
            let (mut known, mut denied) = (CandidateSet::EMPTY, CandidateSet::EMPTY);
            for answer in row.answers.iter().filter(|a| a.replaced_at.is_none()) {
                if let Some(i) = ids.iter().position(|id| *id == answer.given.state) {
                    // Learning reads only sure answers.
                    match answer.given.answer() {
                        Answer::Yes => known.insert(i),
                        Answer::No => denied.insert(i),
                        Answer::NotSure => {}
                    }
                }
            }
            (known, denied)
        })
        .collect())
}

/// How a page publishes participant ids.
enum Publish {
    AsGiven,
    Pseudonyms(String),
    Omit,
}

fn row_of(
    row: StudyRecord,
    publish: &Publish,
    code: Option<&str>,
    words: Option<&Lexicon>,
) -> Result<StudyRow, Problem> {
    let answers = row.timed_answers()?;
    let (outcome_kind, subgoals) = ending(row.step.as_ref().map(|s| &s.0), words)?;
    let abandoned = row.status == Status::AwaitingAnswer
        && row.abandons_at.is_some_and(|at| at <= now_millis());
    let status = if abandoned {
        Status::Abandoned
    } else {
        row.status
    };
    let participant = match publish {
        Publish::AsGiven => Some(row.participant),
        Publish::Pseudonyms(secret) => Some(row.participant.map(|p| keys::pseudonym(secret, &p))),
        Publish::Omit => None,
    };
    let attributes = (row.attributes.as_deref())
        .map(serde_json::from_str)
        .transpose()
        .map_err(Problem::internal)?;
    Ok(StudyRow {
        id: row.id,
        created_at: row.created_at,
        finished_at: row.finished_at,
        prior_version: row.prior_version,
        questions: (answers.iter())
            .filter(|a| a.asked && a.replaced_at.is_none())
            .count(),
        answers,
        outcome_kind,
        subgoals,
        participant,
        attributes,
        condition: row
            .condition
            .unwrap_or_else(|| DEFAULT_CONDITION.to_owned()),
        completion_code: code
            .filter(|_| status == Status::Finished)
            .map(str::to_owned),
        status,
        consented_at: row.consented_at,
    })
}
