//! The HTTP API through the real router and a real SQLite file per test
//! (`tests/api_postgres` runs the same tests on PostgreSQL).

mod helpers;
mod mcp;
mod messages;
#[path = "../support/postgres.rs"]
mod postgres;
mod sessions;
mod soak;
mod waiting;

/// The store these tests run on.
const STORE: helpers::StoreKind = helpers::StoreKind::Sqlite;
