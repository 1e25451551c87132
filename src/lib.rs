//! implicit-goals: finds what a user wanted but never said, asks the fewest
//! questions in expectation, and returns a policy that honours every true
//! implicit subgoal.
#![deny(missing_docs)]

pub mod api;
pub mod app;
pub mod bench;
pub mod cli;
pub mod expiry;
pub mod planning;
pub mod request;
pub mod server;
pub mod session;
pub mod store;
pub mod worker;
