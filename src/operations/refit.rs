//! Learning a scenario's prior from its people (docs/method.md, Learning
//! from the people who answered): once `refit_every` more of its sessions
//! have finished since a learning condition's latest version, a new
//! version of that condition's prior is fitted on the answers of all the
//! scenario's finished sessions, of every condition (they are answers of
//! the same people), and stored, in the background,
//! never on a request's path. The fit is deterministic, so every process
//! that fits the same sessions stores the same version; the first to store
//! it wins and the others' are dropped.

use tracing::{info, warn, Instrument};

use super::study::finished_answers;
use super::versions::{prepare_planner, scenario_planning_inputs};
use crate::blocking::run_blocking;
use crate::problem::Problem;
use crate::request::{stored_scenario_settings, ScenarioSettings};
use crate::state::AppState;
use crate::store::records::PriorRow;
use crate::views::scenario::{class_views, StoredPrior};
use implicit_goals_core::learning::fit;

/// Fits a new version of `scenario`'s prior in the background if one is
/// due (and none is being fitted here already).
pub fn refit_soon(state: &AppState, scenario: &str) {
    if !state.versions.start_fit(scenario) {
        return;
    }
    let (state, scenario) = (state.clone(), scenario.to_owned());
    let span = tracing::info_span!("refit", scenario = %scenario);
    tokio::spawn(
        async move {
            while let Ok(true) = refit_if_due(&state, &scenario).await.inspect_err(|e| {
                warn!(error = e.detail(), "cannot fit the scenario's prior");
            }) {}
            state.versions.end_fit(&scenario);
        }
        .instrument(span),
    );
}

/// Fits and stores the next version of each learning condition's prior
/// for which `refit_every` sessions finished since its latest; whether one
/// was stored.
pub async fn refit_if_due(state: &AppState, scenario: &str) -> Result<bool, Problem> {
    let Some((row, _)) = state.store.get(scenario).await? else {
        return Ok(false);
    };
    let settings = stored_scenario_settings(&row.request);
    let mut stored = false;
    for (i, name) in settings.conditions.names().iter().enumerate() {
        if settings.conditions.learns(i, settings.learn) {
            stored |= refit_condition_if_due(state, scenario, name, &settings).await?;
        }
    }
    Ok(stored)
}

async fn refit_condition_if_due(
    state: &AppState,
    scenario: &str,
    condition: &str,
    settings: &ScenarioSettings,
) -> Result<bool, Problem> {
    let latest = state.store.prior(scenario, condition, None).await?;
    let (version, used) = latest.map_or((0, 0), |p| (p.version, p.sessions_used));
    let counts = state.store.session_counts(scenario).await?;
    if counts.finished - used < i64::from(settings.refit_every) {
        return Ok(false);
    }
    let (ids, declared) = scenario_planning_inputs(state, scenario, condition).await?;
    let sessions = finished_answers(state, scenario, &ids).await?;
    let strength = settings.prior_strength;
    let started = std::time::Instant::now();
    let (stored, n) = run_blocking(move || {
        let fitted = fit(&sessions, &declared, strength);
        let stored = StoredPrior {
            classes: class_views(&fitted.mixture, &ids),
            log_likelihood: fitted.log_likelihood,
            bic: fitted.bic,
        };
        (stored, sessions.len())
    })
    .await
    .map_err(|_| Problem::internal("the fit of a prior stopped"))?;
    let row = PriorRow {
        version: version + 1,
        sessions_used: n as i64,
        prior: serde_json::to_string(&stored).expect("a prior serializes"),
    };
    // Its planner first, so that no join in this process waits for it
    // (under a prior of many classes planning can take a minute).
    prepare_planner(state, scenario, condition, &row).await?;
    let stored_now = state.store.insert_prior(scenario, condition, &row).await?;
    crate::measures::refit();
    info!(
        condition,
        version = row.version,
        sessions = n,
        classes = stored.classes.len(),
        elapsed_ms = started.elapsed().as_millis() as u64,
        stored = stored_now,
        "fitted the scenario's prior"
    );
    state.live.changes.changed(scenario);
    Ok(stored_now)
}
