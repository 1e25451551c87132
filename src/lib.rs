//! implicit-goals: finds what a user wanted but never said, asks the fewest
//! questions in expectation, and returns a policy that honours every true
//! implicit subgoal.
#![deny(missing_docs)]

pub mod api;
pub mod app;
pub mod bench;
pub mod blocking;
pub mod changes;
pub mod cli;
pub mod examples;
pub mod expiry;
pub mod mcp;
pub mod operations;
pub mod problem;
pub mod request;
pub mod server;
pub mod session;
pub mod store;
pub mod stored;
pub mod warnings;
pub mod web;
pub mod worker;
