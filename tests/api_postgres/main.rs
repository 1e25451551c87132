//! The HTTP API tests of `tests/api` on PostgreSQL: a database of their
//! own per test, on `TEST_DATABASE_URL` or a throwaway cluster.

#[path = "../api/helpers.rs"]
mod helpers;
#[path = "../api/mcp.rs"]
mod mcp;
#[path = "../support/postgres.rs"]
mod postgres;
#[path = "../api/sessions.rs"]
mod sessions;
#[path = "../api/waiting.rs"]
mod waiting;

/// The store these tests run on.
const STORE: helpers::StoreKind = helpers::StoreKind::Postgres;
