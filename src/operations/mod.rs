//! The session operations (docs/api.md), one code path each, for every face:
//! the HTTP routes and the MCP tools call these and only add their own way
//! of reading arguments and showing results.

mod answer;
mod create;
mod delete;
mod ids;
mod load;
mod policy;
mod query;
mod read;
mod refusals;
mod session_request;

pub use answer::answer;
pub use create::create;
pub use delete::delete;
pub use ids::{bad_id, check_id};
pub use policy::policy;
pub use query::{next_query, no_query, questions, NextQueryOr};
pub use read::{hold, is_computing, session, snapshot, Snapshot, MAX_WAIT_SECS};
pub use session_request::{session_request, ModelForms};
