//! The versions of a scenario's prior: which one a new session takes, each
//! version's planner (one per process, shared by its sessions), and each
//! version as the API shows it.

use std::sync::Arc;

use super::scenario_row::load_scenario;
use super::words::step_in_words;
use crate::blocking::run_blocking;
use crate::live::versions::VersionPlanner;
use crate::live::SessionPlanner;
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::analysis::restore_planner;
use crate::store::records::{PriorRow, SessionRow};
use crate::store::steps::{StepRecord, StoredStep};
use crate::views::scenario::{class_views, mixture_of, PriorView, StoredPrior};
use crate::views::status::Status;
use implicit_goals_core::learning::Mixture;
use implicit_goals_core::Budget;

/// The version a session of `scenario` created now takes: the latest fit
/// of a scenario that learns, else the declared prior (0).
pub(super) async fn current_version(
    state: &AppState,
    scenario: &SessionRow,
) -> Result<i64, Problem> {
    let learn = stored_scenario_settings(&scenario.request).learn;
    version_now(state, &scenario.id, learn).await
}

/// The version a session of scenario `id` (which learns, or not) created
/// now takes.
pub(super) async fn version_now(state: &AppState, id: &str, learn: bool) -> Result<i64, Problem> {
    if !learn {
        return Ok(0);
    }
    Ok((state.store.prior(id, None).await?).map_or(0, |row| row.version))
}

/// The planner of a scenario's version, built once per process: restored
/// from the scenario's analysis (no bottleneck, achievability or value
/// computation), under the version's prior.
pub(super) async fn version_planner(
    state: &AppState,
    scenario: &str,
    version: i64,
) -> Result<Arc<VersionPlanner>, Problem> {
    if let Some(kept) = state.versions.get(scenario, version) {
        return Ok(kept);
    }
    let row = load_scenario(state, scenario).await?;
    let prior = match version {
        0 => None,
        _ => Some(
            (state.store.prior(scenario, Some(version)).await?).ok_or_else(|| {
                Problem::internal(format!(
                    "scenario {scenario} has no prior version {version}"
                ))
            })?,
        ),
    };
    let (budget, timeout) = (state.settings.budget, state.settings.request_timeout);
    let built = run_blocking(move || build(row, prior, budget, timeout))
        .await
        .map_err(Problem::internal)??;
    Ok(state.versions.keep(scenario, version, built))
}

fn build(
    row: SessionRow,
    prior: Option<PriorRow>,
    budget: Budget,
    timeout: std::time::Duration,
) -> Result<VersionPlanner, Problem> {
    let mut planner = restore_planner(&row, budget).map_err(Problem::internal)?;
    let progress = row.stored_progress();
    let (status, step) = match prior {
        None => {
            let Some(step) = row.step else {
                return Err(Problem::internal(format!(
                    "scenario {} has no step",
                    row.id
                )));
            };
            (row.status, step.0)
        }
        Some(prior) => {
            let stored: StoredPrior =
                serde_json::from_str(&prior.prior).map_err(Problem::internal)?;
            let ids = candidate_ids(&planner);
            let mixture = mixture_of(&stored.classes, &ids).map_err(Problem::internal)?;
            planner.use_prior(mixture).map_err(Problem::internal)?;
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
    })
}

/// The candidates' ids, in candidate order.
pub(super) fn candidate_ids(planner: &implicit_goals_core::Planner) -> Vec<String> {
    let task = planner.task();
    (planner.analysis().candidates.iter())
        .map(|&s| task.states[s as usize].id.clone())
        .collect()
}

/// A version of a computed scenario's prior (none: the current one);
/// `404` for a version that does not exist.
pub(super) async fn prior_view(
    state: &AppState,
    scenario: &SessionRow,
    version: Option<i64>,
) -> Result<PriorView, Problem> {
    let version = match version {
        Some(v) => v,
        None => current_version(state, scenario).await?,
    };
    if version == 0 {
        let declared = version_planner(state, &scenario.id, 0).await?;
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
    let row = (state.store.prior(&scenario.id, Some(version)).await?)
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

/// What a fit of scenario `id` needs of its planning: the candidates' ids
/// and their declared priors, in candidate order.
pub(super) async fn scenario_planning_inputs(
    state: &AppState,
    id: &str,
) -> Result<(Vec<String>, Vec<f64>), Problem> {
    let declared = version_planner(state, id, 0).await?;
    let planner = (declared.planner.planner)
        .lock()
        .map_err(|_| Problem::internal("a planner lock was poisoned"))?;
    Ok((candidate_ids(&planner), planner.declared_prior().to_vec()))
}
