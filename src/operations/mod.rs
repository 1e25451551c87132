//! The session and scenario operations (docs/api.md), one code path each,
//! for every face:
//! the HTTP routes and the MCP tools call these and only add their own way
//! of reading arguments and showing results.

mod access;
mod answer;
mod body;
mod create;
mod delete;
mod ids;
mod join;
mod load;
mod planners;
mod policy;
mod query;
mod read;
mod refit;
mod refusals;
mod scenario_create;
mod scenario_read;
mod scenario_row;
mod session_request;
mod start;
mod study;
mod versions;
mod words;

pub use access::{may_start, permit, resolve, Access, Needs};
pub use answer::answer;
pub use create::create;
pub use delete::{delete, delete_scenario};
pub use ids::{bad_id, SessionId};
pub use join::{close_scenario, join_view, replace_join_key};
pub use policy::policy;
pub use query::{next_query, no_query, questions, NextQueryOr};
pub use read::{hold, is_computing, session, snapshot, Snapshot, MAX_WAIT_SECS};
pub use refit::{refit_if_due, refit_soon};
pub use scenario_create::create_scenario;
pub use scenario_read::{prior, scenario, scenario_snapshot, ScenarioSnapshot};
pub use session_request::{scenario_request, session_request, ModelForms};
pub use start::Created;
pub use study::{study_page, Participants, StudyPage, MAX_PAGE};
