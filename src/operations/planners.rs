//! A session's planner and words: the cached ones, ones restored from the
//! store, or, for a session of a scenario, its scenario version's shared
//! ones.

use super::load::condition_of;
use super::versions::version_planner;
use crate::blocking::run_blocking;
use crate::live::SessionPlanner;
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::analysis::restore_planner;
use crate::store::records::SessionRow;

/// The session's planner: the cached one, or one restored from the store.
/// A session of a scenario shares its scenario version's planner.
pub(super) async fn planner_of(
    state: &AppState,
    row: &SessionRow,
) -> Result<SessionPlanner, Problem> {
    if let Some(scenario) = &row.scenario_id {
        let version = row.prior_version.unwrap_or(0);
        return Ok(version_planner(state, scenario, condition_of(row), version)
            .await?
            .planner
            .clone());
    }
    let warnings = row.warnings.0.len();
    let cached = state.live.planner(&row.id, warnings);
    crate::measures::planner_lookup(cached.is_some());
    if let Some(planner) = cached {
        return Ok(planner);
    }
    let (stored, budget) = (row.clone(), state.settings.budget);
    let planner = run_blocking(move || restore_planner(&stored, budget))
        .await
        .map_err(Problem::internal)?
        .map_err(Problem::internal)?;
    Ok(state.live.keep_planner(&row.id, planner, warnings))
}
