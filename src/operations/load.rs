//! Reading a stored session for an operation: its row and answers, and
//! its body.
//! A session of a scenario that still waits for its scenario's computation
//! shows the scenario's status, and takes the scenario's start once it
//! exists. A scenario's sessions do not store their results: they are
//! their version's, from the version's planner.

use sqlx::types::Json;

use super::ids::SessionId;
use super::versions::version_planner;
use crate::clock::{now_millis, rfc3339_of_millis};
use crate::participation::{completion_url, Participation};
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::records::{Adoption, AnswerRow, SessionRow, Started};
use crate::views::body::{Answer, CompletionView, SessionBody, SessionRecord};
use crate::views::status::Status;

/// The stored session and its answers; `400` for what cannot be an id,
/// `404` for an unknown or expired one.
pub(super) async fn load(
    state: &AppState,
    id: &str,
) -> Result<(SessionRow, Vec<AnswerRow>), Problem> {
    load_session(state, &SessionId::parse(id)?).await
}

/// The stored session `id` and its answers; `404` for an unknown or
/// expired one.
pub(super) async fn load_session(
    state: &AppState,
    id: &SessionId,
) -> Result<(SessionRow, Vec<AnswerRow>), Problem> {
    let id = id.as_str();
    let (mut row, answers) = (state.store.get(id).await?)
        .filter(|(row, _)| !row.is_scenario())
        .ok_or_else(|| Problem::not_found(format!("no session {id:?}")))?;
    if let (Some(scenario), Status::Queued) = (row.scenario_id.clone(), row.status) {
        follow_scenario(state, &mut row, &scenario).await?;
    }
    settle(&mut row, now_millis());
    with_version_results(state, &mut row).await?;
    Ok((row, answers))
}

/// A session of a scenario that waits for an answer past its time reads as
/// `abandoned` (it is never stored so: the time it had is).
pub(super) fn settle(row: &mut SessionRow, now: i64) {
    let waiting = row.status == Status::AwaitingAnswer && row.scenario_id.is_some();
    if waiting && row.abandons_at.is_some_and(|at| at <= now) {
        row.status = Status::Abandoned;
    }
}

/// Gives a computed session of a scenario its version's results.
pub(super) async fn with_version_results(
    state: &AppState,
    row: &mut SessionRow,
) -> Result<(), Problem> {
    let computed = matches!(row.status, Status::AwaitingAnswer | Status::Finished);
    if let (Some(scenario), Some(version), None, true) =
        (&row.scenario_id, row.prior_version, &row.results, computed)
    {
        let kept = version_planner(state, scenario, version).await?;
        row.results = Some(Json(kept.results.clone()));
    }
    Ok(())
}

/// A waiting session of `scenario`: while the scenario computes, its status
/// and progress; once computed, its start (stored, so that it is the
/// session's from now on); once failed, its failure.
async fn follow_scenario(
    state: &AppState,
    row: &mut SessionRow,
    scenario: &str,
) -> Result<(), Problem> {
    state.live.changes.follow(&row.id, scenario);
    let Some((source, _)) = state.store.get(scenario).await? else {
        return Err(Problem::not_found(format!("no session {:?}", row.id)));
    };
    match source.status {
        Status::Queued | Status::Computing => {
            let progress =
                (state.live.computations.progress(scenario)).or_else(|| source.stored_progress());
            row.status = source.status;
            row.progress = Some(Json(progress));
        }
        // A scenario's own row is never abandoned.
        Status::Failed | Status::Abandoned => {
            let failure = source.failure.clone().unwrap_or_default();
            state
                .store
                .adopt(&row.id, &Adoption::Failed(&failure))
                .await?;
            row.status = Status::Failed;
            row.failure = Some(failure);
        }
        Status::AwaitingAnswer | Status::Finished => {
            let Some(step) = &source.step else {
                return Err(Problem::internal(format!(
                    "scenario {scenario} is computed but has no step"
                )));
            };
            let start = Started {
                status: source.status,
                prior_version: 0,
                step: &step.0,
                progress: source.stored_progress(),
            };
            let warnings = &source.warnings.0;
            state
                .store
                .adopt(&row.id, &Adoption::Computed { start, warnings })
                .await?;
            row.status = source.status;
            row.progress = Some(Json(source.stored_progress()));
            row.prior_version = Some(0);
            row.step = Some(step.clone());
            row.warnings = source.warnings.clone();
        }
    }
    Ok(())
}

/// The rules of taking part in the scenario of `row`, if it has one.
async fn rules_of(state: &AppState, row: &SessionRow) -> Result<Option<Participation>, Problem> {
    let Some(scenario) = row.scenario_id.as_deref() else {
        return Ok(None);
    };
    Ok(match state.versions.head(scenario) {
        Some(head) => Some(head.participation.clone()),
        None => (state.store.get(scenario).await?)
            .map(|(source, _)| stored_scenario_settings(&source.request).participation),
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
        completion: completion(
            rules.as_ref(),
            row.status,
            row.participant.as_deref(),
            &row.id,
        ),
        show_drawing: rules.is_some_and(|r| r.shows_drawing()),
    };
    let results = row.results.as_ref().map(|r| r.0.clone());
    let step = row.step.as_ref().map(|s| s.0.clone());
    Ok(SessionBody::assemble(record, results, step))
}
