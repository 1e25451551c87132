//! The versions of the prior of each condition of a scenario: which one a
//! new session takes, each version's planner (one per process, shared by
//! its sessions), and each version as the API shows it. A condition's
//! planner is the scenario's analysis under the condition's options.

use std::sync::Arc;

use super::scenario_row::load_scenario;
use super::words::step_in_words;
use crate::blocking::run_blocking;
use crate::live::versions::{Finding, VersionPlanner};
use crate::live::SessionPlanner;
use crate::problem::Problem;
use crate::request::{condition_request, parse_session_request, stored_scenario_settings};
use crate::state::AppState;
use crate::store::analysis::{restore_planner, restore_with_task};
use crate::store::records::{PriorRow, SessionRow};
use crate::store::steps::{StepRecord, StoredStep};
use crate::views::options::options_view;
use crate::views::scenario::{class_views, mixture_of, PriorView, StoredPrior};
use crate::views::status::Status;
use implicit_goals_core::learning::Mixture;
use implicit_goals_core::{Budget, Planner, SizeLimits};

/// The version a session of condition `condition` of `scenario` created
/// now takes: the latest fit of a condition that learns, else the declared
/// prior (0).
pub(super) async fn current_version(
    state: &AppState,
    scenario: &SessionRow,
    condition: &str,
) -> Result<i64, Problem> {
    let settings = stored_scenario_settings(&scenario.request);
    let index = settings.conditions.position(condition).unwrap_or(0);
    let learns = settings.conditions.learns(index, settings.learn);
    version_now(state, &scenario.id, condition, learns).await
}

/// The version a session of condition `condition` (which learns, or not)
/// of scenario `id` created now takes.
pub(super) async fn version_now(
    state: &AppState,
    id: &str,
    condition: &str,
    learns: bool,
) -> Result<i64, Problem> {
    if !learns {
        return Ok(0);
    }
    Ok((state.store.prior(id, condition, None).await?).map_or(0, |row| row.version))
}

/// The planner of a version of a scenario's condition, built once per
/// process: restored from the scenario's analysis (no bottleneck,
/// achievability or value computation), under the condition's options and
/// the version's prior.
pub(super) async fn version_planner(
    state: &AppState,
    scenario: &str,
    condition: &str,
    version: i64,
) -> Result<Arc<VersionPlanner>, Problem> {
    // A build ends with its planner kept, or failed: then the next caller
    // builds it again and hears why.
    for _ in 0..2 {
        match state.versions.find(scenario, condition, version) {
            Finding::Kept(kept) => return Ok(kept),
            Finding::Building(mut done) => {
                let _ = done.wait_for(|&done| done).await;
            }
            Finding::Build(ticket) => {
                // Spawned, so that a request that stops waiting (its
                // timeout) leaves the build to finish for the next one.
                let (state, scenario, condition) =
                    (state.clone(), scenario.to_owned(), condition.to_owned());
                return tokio::spawn(async move {
                    let built = build_planner(&state, &scenario, &condition, version).await;
                    let (planner, failure) = match built {
                        Ok(planner) => (Some(planner), None),
                        Err(problem) => (None, Some(problem)),
                    };
                    let kept = state.versions.built(ticket, planner);
                    kept.ok_or_else(|| failure.unwrap_or_else(|| Problem::internal("no planner")))
                })
                .await
                .map_err(Problem::internal)?;
            }
        }
    }
    Err(Problem::unavailable(format!(
        "the planner of condition {condition:?} of scenario {scenario} could not be built; \
         try again"
    )))
}

/// Builds and keeps the planner of version `prior` (not stored yet) of a
/// scenario's condition, unless it is kept or being built.
pub(super) async fn prepare_planner(
    state: &AppState,
    scenario: &str,
    condition: &str,
    prior: &PriorRow,
) -> Result<(), Problem> {
    let Finding::Build(ticket) = state.versions.find(scenario, condition, prior.version) else {
        return Ok(());
    };
    let built = async {
        let row = load_scenario(state, scenario).await?;
        let (budget, timeout) = (state.settings.budget, state.settings.request_timeout);
        let (name, prior) = (condition.to_owned(), prior.clone());
        run_blocking(move || build(row, &name, Some(prior), budget, timeout))
            .await
            .map_err(Problem::internal)?
    }
    .await;
    match built {
        Ok(planner) => {
            state.versions.built(ticket, Some(planner));
            Ok(())
        }
        Err(problem) => {
            state.versions.built(ticket, None);
            Err(problem)
        }
    }
}

/// Builds the planner of a version of a scenario's condition.
async fn build_planner(
    state: &AppState,
    scenario: &str,
    condition: &str,
    version: i64,
) -> Result<VersionPlanner, Problem> {
    let row = load_scenario(state, scenario).await?;
    let prior = match version {
        0 => None,
        _ => Some(
            (state
                .store
                .prior(scenario, condition, Some(version))
                .await?)
                .ok_or_else(|| {
                    Problem::internal(format!(
                    "condition {condition:?} of scenario {scenario} has no prior version {version}"
                ))
                })?,
        ),
    };
    let (budget, timeout) = (state.settings.budget, state.settings.request_timeout);
    let name = condition.to_owned();
    run_blocking(move || build(row, &name, prior, budget, timeout))
        .await
        .map_err(Problem::internal)?
}

/// The planner of a scenario's condition, with its options echo: the
/// scenario's own for the default condition, else the scenario's analysis
/// under the condition's options, its expected costs recomputed under them
/// (and then whether the condition was named is true).
fn condition_planner(
    row: &SessionRow,
    condition: &str,
    budget: Budget,
) -> Result<(Planner, serde_json::Value, bool), Problem> {
    let settings = stored_scenario_settings(&row.request);
    let index = (settings.conditions.position(condition)).ok_or_else(|| {
        Problem::internal(format!(
            "scenario {} has no condition {condition:?}",
            row.id
        ))
    })?;
    if settings.conditions.condition(index).is_none() {
        let planner = restore_planner(row, budget).map_err(Problem::internal)?;
        return Ok((planner, row.options.0.clone(), false));
    }
    let text = condition_request(&row.request, &settings.conditions, index);
    let (request, task) = parse_session_request(text.as_bytes(), &SizeLimits::NONE)
        .map_err(|e| Problem::internal(format!("a stored condition no longer validates: {e:?}")))?;
    let options = options_view(&task.options, request.options.as_ref());
    let mut planner = restore_with_task(row, task, budget).map_err(Problem::internal)?;
    let declared = Mixture::independent(planner.declared_prior());
    planner.use_prior(declared).map_err(Problem::internal)?;
    Ok((planner, options, true))
}

fn build(
    row: SessionRow,
    condition: &str,
    prior: Option<PriorRow>,
    budget: Budget,
    timeout: std::time::Duration,
) -> Result<VersionPlanner, Problem> {
    let (mut planner, options, named) = condition_planner(&row, condition, budget)?;
    let progress = row.stored_progress();
    let (status, step) = match prior {
        None if !named => {
            let Some(step) = row.step else {
                return Err(Problem::internal(format!(
                    "scenario {} has no step",
                    row.id
                )));
            };
            (row.status, step.0)
        }
        prior => {
            if let Some(prior) = prior {
                let stored: StoredPrior =
                    serde_json::from_str(&prior.prior).map_err(Problem::internal)?;
                let ids = candidate_ids(&planner);
                let mixture = mixture_of(&stored.classes, &ids).map_err(Problem::internal)?;
                planner.use_prior(mixture).map_err(Problem::internal)?;
            }
            let deadline = std::time::Instant::now() + timeout;
            let step = planner
                .step(&[], Some(deadline))
                .map_err(|e| Problem::unavailable(e.to_string()))?;
            (
                Status::after(&step),
                StoredStep::Record(StepRecord::of(&step, 0)),
            )
        }
    };
    let planner = SessionPlanner::new(planner);
    let step_view = step_in_words(&step, Some(&planner.words))?;
    Ok(VersionPlanner {
        planner,
        status,
        step,
        step_view,
        progress,
        options,
    })
}

/// The candidates' ids, in candidate order.
pub(super) fn candidate_ids(planner: &implicit_goals_core::Planner) -> Vec<String> {
    let task = planner.task();
    (planner.analysis().candidates.iter())
        .map(|&s| task.states[s as usize].id.clone())
        .collect()
}

/// A version of the prior of a computed scenario's condition (none: the
/// current one); `404` for a version that does not exist.
pub(super) async fn prior_view(
    state: &AppState,
    scenario: &SessionRow,
    condition: &str,
    version: Option<i64>,
) -> Result<PriorView, Problem> {
    let version = match version {
        Some(v) => v,
        None => current_version(state, scenario, condition).await?,
    };
    if version == 0 {
        let declared = version_planner(state, &scenario.id, condition, 0).await?;
        let planner = (declared.planner.planner)
            .lock()
            .map_err(|_| Problem::internal("a planner lock was poisoned"))?;
        let mixture = Mixture::independent(planner.declared_prior());
        return Ok(PriorView {
            version: 0,
            sessions_used: 0,
            classes: class_views(&mixture, &candidate_ids(&planner)),
            log_likelihood: None,
            bic: None,
        });
    }
    let row = (state
        .store
        .prior(&scenario.id, condition, Some(version))
        .await?)
        .filter(|_| version > 0)
        .ok_or_else(|| {
            Problem::not_found(format!(
                "scenario {:?} has no prior version {version}",
                scenario.id
            ))
            .at("/version", "no such version")
        })?;
    let stored: StoredPrior = serde_json::from_str(&row.prior).map_err(Problem::internal)?;
    Ok(PriorView {
        version: row.version,
        sessions_used: row.sessions_used,
        classes: stored.classes,
        log_likelihood: Some(stored.log_likelihood),
        bic: Some(stored.bic),
    })
}

/// What a fit of condition `condition` of scenario `id` needs of its
/// planning: the candidates' ids and their declared priors, in candidate
/// order.
pub(super) async fn scenario_planning_inputs(
    state: &AppState,
    id: &str,
    condition: &str,
) -> Result<(Vec<String>, Vec<f64>), Problem> {
    let declared = version_planner(state, id, condition, 0).await?;
    let planner = (declared.planner.planner)
        .lock()
        .map_err(|_| Problem::internal("a planner lock was poisoned"))?;
    Ok((candidate_ids(&planner), planner.declared_prior().to_vec()))
}
