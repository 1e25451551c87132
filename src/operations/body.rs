//! A session's body from its stored row and answers, with the progress of
//! a computation running here and, for a scenario's session, what its
//! scenario's rules add (the completion, the drawing).

use std::sync::Arc;

use crate::clock::rfc3339_of_millis;
use crate::live::versions::ScenarioHead;
use crate::participation::{completion_url, Participation};
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::records::{AnswerRow, SessionRow};
use crate::views::body::{Answer, CompletionView, SessionBody, SessionRecord};
use crate::views::status::Status;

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
/// running here.
pub(super) async fn body_of(
    state: &AppState,
    row: &SessionRow,
    answers: &[AnswerRow],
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
            .map(|a| Answer {
                state: a.state.clone(),
                is_subgoal: a.is_subgoal,
            })
            .collect(),
        failure: row.failure.clone(),
        warnings: row.warnings.0.clone(),
        expires_at: row.expires_at.map(rfc3339_of_millis),
        scenario: row.scenario_id.clone(),
        prior_version: row.prior_version,
        completion: completion(rules, row.status, row.participant.as_deref(), &row.id),
        show_drawing: rules.is_some_and(|r| r.shows_drawing()),
    };
    let results = row.results.as_ref().map(|r| r.0.clone());
    let step = row.step.as_ref().map(|s| s.0.clone());
    Ok(SessionBody::assemble(record, results, step))
}
