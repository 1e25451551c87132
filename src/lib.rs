//! implicit-goals: finds what a user wanted but never said, asks the fewest
//! questions in expectation, and returns a policy that honours every true
//! implicit subgoal.
//!
//! The service over the planning core (`implicit_goals_core`). Imports run
//! one way, from the bottom up:
//!
//! - at the bottom, the time as the service writes it ([`clock`]), CPU work
//!   off the async threads ([`blocking`]), entity tags ([`entity_tags`]) and
//!   the bundled examples ([`examples`]);
//! - the bodies a client posts, parsed and validated ([`request`]);
//! - the bodies the service answers with ([`views`]);
//! - the sessions in SQLite or PostgreSQL ([`store`]);
//! - an operation's error, RFC 9457's problem ([`problem`]);
//! - the settings and their defaults ([`settings`]), the sessions in use in
//!   memory ([`live`]) and the state everything shares ([`state`]);
//! - the session operations, one code path each ([`operations`]);
//! - the faces: the HTTP API ([`api`]), the web page ([`web`]), the MCP
//!   tools ([`mcp`]), `analyze` and `solve` ([`cli`]) and the paper's
//!   experiment ([`experiment`]); beside them, what runs with them: start-up,
//!   the worker, expiry, the relay of other processes' changes, logging and
//!   signals ([`runtime`]);
//! - the command line's flags ([`flags`]);
//! - at the top, the two ways the service runs ([`server`]).
#![deny(missing_docs)]

pub mod blocking;
pub mod clock;
pub mod entity_tags;
pub mod examples;

pub mod request;
pub mod views;

pub mod store;

pub mod problem;

pub mod live;
pub mod settings;
pub mod state;

pub mod operations;

pub mod api;
pub mod cli;
pub mod experiment;
pub mod mcp;
pub mod runtime;
pub mod web;

pub mod flags;

pub mod server;
