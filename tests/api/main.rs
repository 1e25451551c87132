//! The HTTP API through the real router, one binary for both stores: each
//! test body takes a `harness::Store`, and `on_both_stores!` runs it as
//! `<file>::<test>::sqlite`, on a real SQLite file, and
//! `<file>::<test>::postgres`, on a PostgreSQL database of its own
//! (`TEST_DATABASE_URL` or a throwaway cluster; without either those pass
//! after one loud line). `cargo test --test api postgres` runs the
//! PostgreSQL ones alone. Every response is checked against `openapi.yaml`.
//! `messages` and `soak` run on SQLite only.

mod conformance;
mod harness;

mod answers;
mod auth;
mod budgets;
mod changes;
mod conditions;
mod cors;
mod etags;
mod events;
mod expiry;
mod health;
mod idempotency;
mod keys;
mod learning;
mod mcp;
mod messages;
mod metrics;
mod migrations;
mod not_sure;
mod openapi;
mod page;
mod priced;
mod questions;
mod scenario_data;
mod scenario_lifetime;
mod scenario_support;
mod scenarios;
mod sessions;
mod soak;
mod stored_steps;
mod study;
mod tallies;
mod validation;
mod waiting;
