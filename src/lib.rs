//! implicit-goals: finds what a user wanted but never said, asks the fewest
//! questions in expectation, and returns a policy that honours every true
//! implicit subgoal.
#![deny(missing_docs)]

pub mod api;
pub mod blocking;
pub mod cli;
pub mod clock;
pub mod entity_tags;
pub mod examples;
pub mod experiment;
pub mod flags;
pub mod live;
pub mod mcp;
pub mod operations;
pub mod problem;
pub mod request;
pub mod runtime;
pub mod server;
pub mod settings;
pub mod state;
pub mod store;
pub mod views;
pub mod web;
