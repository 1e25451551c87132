//! What a participant sees of a scenario before joining it, and the
//! operator's replacement of its join key and closing of it.

use super::ids::SessionId;
use super::scenario_read::{scenario_snapshot, ScenarioSnapshot};
use super::scenario_row::load_scenario;
use crate::clock::now_millis;
use crate::participation::Participation;
use crate::problem::Problem;
use crate::request::stored_scenario_settings;
use crate::state::AppState;
use crate::store::records::SessionRow;
use crate::views::scenario::JoinView;
use crate::views::status::Status;

/// The join view of scenario `id`: its name, status, intro and consent
/// text, and whether it takes joins now; nothing of its people.
pub async fn join_view(state: &AppState, id: &SessionId) -> Result<JoinView, Problem> {
    let id = id.as_str();
    let row = load_scenario(state, id).await?;
    let settings = stored_scenario_settings(&row.request);
    Ok(JoinView {
        accepting: accepting(state, &row, &settings.participation).await?,
        id: row.id,
        name: row.name,
        status: row.status,
        intro: settings.participation.intro,
        consent: settings.participation.consent,
    })
}

/// Replaces scenario `id`'s join key: joins with the old one stop working,
/// the sessions' keys stay valid. The scenario with its new key.
pub async fn replace_join_key(
    state: &AppState,
    scenario: &SessionId,
) -> Result<ScenarioSnapshot, Problem> {
    let id = scenario.as_str();
    load_scenario(state, id).await?;
    let replaced = state.store.replace_join_key(id).await?;
    // Forgotten after the store's change too, in case a request read the
    // old key in between.
    state.keys.forget_joins(id);
    if replaced.is_none() {
        return Err(Problem::not_found(format!("no scenario {id:?}")));
    }
    state.live.changes.changed(id);
    scenario_snapshot(state, scenario, false).await
}

/// Whether scenario `row` takes a join now: computed or computing, not
/// closed, before its closing time, below its number of sessions.
pub(super) async fn accepting(
    state: &AppState,
    row: &SessionRow,
    rules: &Participation,
) -> Result<bool, Problem> {
    let open = row.status != Status::Failed
        && row.closed_at.is_none()
        && rules.closes_at_millis().is_none_or(|at| at > now_millis());
    if !open {
        return Ok(false);
    }
    Ok(match rules.max_sessions {
        Some(max) => state.store.session_counts(&row.id).await?.sessions < max as i64,
        None => true,
    })
}

/// Closes scenario `id` to joins; the scenario.
pub async fn close_scenario(
    state: &AppState,
    scenario: &SessionId,
) -> Result<ScenarioSnapshot, Problem> {
    let id = scenario.as_str();
    load_scenario(state, id).await?;
    if !state.store.close_scenario(id).await? {
        return Err(Problem::not_found(format!("no scenario {id:?}")));
    }
    state.live.changes.changed(id);
    scenario_snapshot(state, scenario, false).await
}
