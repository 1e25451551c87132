//! implicit-goals: finds what a user wanted but never said, asks the fewest
//! questions in expectation, and returns a policy that honours every true
//! implicit subgoal.
//!
//! The service over the planning core (`implicit_goals_core`): the bodies
//! a client posts ([`request`]) and gets back ([`views`]), the sessions in
//! SQLite or PostgreSQL ([`store`]), an operation's error ([`problem`]),
//! the settings ([`settings`]), the sessions in memory ([`live`]), the
//! state every request shares ([`state`]), the session operations, one code
//! path each ([`operations`]); the faces over them: the HTTP API ([`api`]),
//! the web page ([`web`]), the MCP tools ([`mcp`]) and `analyze` and
//! `solve` ([`cli`]); the paper's experiment ([`experiment`]); what runs
//! beside a face ([`runtime`]), the command line's flags ([`flags`]) and
//! the two ways the service runs ([`server`]). Small helpers: [`clock`],
//! [`blocking`], [`entity_tags`], [`examples`], and the participants'
//! keys ([`keys`]).
//!
//! Imports run one way, up the rows that the README's Layout section draws;
//! `tests/layers.rs` holds the modules to that drawing.
#![deny(missing_docs)]

pub mod blocking;
pub mod clock;
pub mod conditions;
pub mod entity_tags;
pub mod examples;
pub mod intervals;
pub mod keys;
pub mod measures;

pub mod participation;
pub mod request;
pub mod views;

pub mod store;

pub mod problem;

pub mod join_limits;
pub mod key_cache;
pub mod live;
pub mod lru;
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
