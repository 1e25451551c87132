//! A session's body from its stored row and answers, with the progress of
//! a computation running here, its results and step in its words, and, for
//! a scenario's session, what its scenario's rules add (the completion, the
//! drawing).

use std::sync::Arc;

use super::planners::planner_of;
use super::words::step_in_words;

use crate::clock::rfc3339_of_millis;
use crate::live::versions::ScenarioHead;
use crate::participation::{completion_url, Participation};
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::records::{AnswerRow, SessionRow};
use crate::store::steps::StoredStep;
use crate::views::body::{Answer, CompletionView, SessionBody, SessionRecord};
use crate::views::lexicon::Lexicon;
use crate::views::results::ResultsView;
use crate::views::status::Status;
use crate::views::step::StepView;

/// The rules of taking part in a scenario: its computed head's, shared
/// (not copied on each read), or read from the stored scenario.
enum Rules {
    Head(Arc<ScenarioHead>),
    Stored(Box<Participation>),
}

impl Rules {
    fn get(&self) -> &Participation {
        match self {
            Rules::Head(head) => &head.participation,
            Rules::Stored(participation) => participation,
        }
    }
}

/// The rules of taking part in the scenario of `row`, if it has one.
async fn rules_of(state: &AppState, row: &SessionRow) -> Result<Option<Rules>, Problem> {
    let Some(scenario) = row.scenario_id.as_deref() else {
        return Ok(None);
    };
    Ok(match state.versions.head(scenario) {
        Some(head) => Some(Rules::Head(head)),
        None => (state.store.get(scenario).await?).map(|(source, _)| {
            Rules::Stored(Box::new(
                stored_scenario_settings(&source.request).participation,
            ))
        }),
    })
}

/// Where a finished session of a scenario sends its participant: the
/// scenario's completion, with the participant and the session put in.
pub(super) fn completion(
    rules: Option<&Participation>,
    status: Status,
    participant: Option<&str>,
    session: &str,
) -> Option<CompletionView> {
    let completion = (rules?.completion.as_ref()).filter(|_| status == Status::Finished)?;
    Some(CompletionView {
        url: (completion.url.as_deref()).map(|t| completion_url(t, participant, session)),
        code: completion.code.clone(),
    })
}

/// The session body of a stored session, with the progress of a computation
/// running here; `words` are its lexicon, when the caller has it.
pub(super) async fn body_of(
    state: &AppState,
    row: &SessionRow,
    answers: &[AnswerRow],
    words: Option<Arc<Lexicon>>,
) -> Result<SessionBody, Problem> {
    let progress = (state.live.computations)
        .progress(&row.id)
        .or_else(|| row.stored_progress());
    let rules = rules_of(state, row).await?;
    let rules = rules.as_ref().map(Rules::get);
    let record = SessionRecord {
        id: row.id.clone(),
        status: row.status,
        created_at: row.created_at.clone(),
        progress,
        options: row.options.0.clone(),
        answers: answers
            .iter()
            .map(|a| Answer::of(&a.state, a.answer))
            .collect(),
        failure: row.failure.clone(),
        warnings: row.warnings.0.clone(),
        expires_at: row.expires_at.map(rfc3339_of_millis),
        scenario: row.scenario_id.clone(),
        prior_version: row.prior_version,
        condition: (row.scenario_id.as_ref()).map(|_| super::load::condition_of(row).to_owned()),
        completion: completion(rules, row.status, row.participant.as_deref(), &row.id),
        show_drawing: rules.is_some_and(|r| r.shows_drawing()),
    };
    let (results, step) = in_words(state, row, words).await?;
    Ok(SessionBody::assemble(record, results, step))
}

/// The session's results and step in words. A session of a scenario shows
/// its version's results while it asks and once finished; any other shows
/// its own once computed.
async fn in_words(
    state: &AppState,
    row: &SessionRow,
    words: Option<Arc<Lexicon>>,
) -> Result<(Option<ResultsView>, Option<StepView>), Problem> {
    let stored = row.step.as_ref().map(|s| &s.0);
    let shows_version = row.scenario_id.is_some()
        && row.prior_version.is_some()
        && matches!(row.status, Status::AwaitingAnswer | Status::Finished);
    let recorded = matches!(stored, Some(StoredStep::Record(_)));
    let words = match words {
        Some(words) => Some(words),
        None if recorded || shows_version => Some(planner_of(state, row).await?.words),
        None => None,
    };
    let step = (stored.map(|s| step_in_words(s, words.as_deref()))).transpose()?;
    let from_words = if row.scenario_id.is_some() {
        shows_version
    } else {
        recorded
    };
    let results = match words {
        Some(words) if from_words => Some(words.results().clone()),
        // A row written before records holds its results in words.
        _ if row.scenario_id.is_none() => row.results.as_ref().map(|r| r.0.clone()),
        _ => None,
    };
    Ok((results, step))
}
