//! The service's settings, independent of how they were given, and the
//! default of each: the flags of `serve` and `mcp` take these defaults, and
//! the README's Configuration table lists them.

use std::time::Duration;

use implicit_goals_core::{Budget, SizeLimits};

use crate::clock::now_millis;

/// The address `serve` listens on by default.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// The database by default: a SQLite file in the working directory.
pub const DEFAULT_DATABASE: &str = "sqlite://implicit-goals.db";

/// The largest request body by default, in bytes.
pub const DEFAULT_BODY_LIMIT: usize = 16 * 1024 * 1024;

/// Seconds a request may take by default.
pub const DEFAULT_REQUEST_TIMEOUT_SECS: u64 = 30;

/// Seconds one session's computation may take by default.
pub const DEFAULT_COMPUTATION_TIMEOUT_SECS: u64 = 300;

/// Live planners kept in memory by default.
pub const DEFAULT_PLANNER_CACHE: usize = 64;

/// Seconds a session lives by default after its creation or last answer: a
/// week.
pub const DEFAULT_SESSION_TTL_SECS: u64 = 7 * 24 * 3600;

/// Unexpired sessions stored at once by default.
pub const DEFAULT_MAX_SESSIONS: usize = 100_000;

/// Seconds a computation's lease lasts without renewal by default.
pub const DEFAULT_LEASE_SECS: u64 = 30;

/// Concurrent computations by default: one per core.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Service settings, independent of how they were given.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Largest accepted request body, in bytes.
    pub body_limit: usize,
    /// Longest a request may take.
    pub request_timeout: Duration,
    /// Longest one session's computation may take.
    pub computation_timeout: Duration,
    /// Concurrent computations.
    pub workers: usize,
    /// Budgets of one computation.
    pub budget: Budget,
    /// Size limits of one request.
    pub limits: SizeLimits,
    /// How many live planners stay in memory.
    pub planner_cache: usize,
    /// When set, `/v1` routes need `Authorization: Bearer <token>`.
    pub api_token: Option<String>,
    /// Origins allowed to call the API from a browser (CORS); none by default.
    pub cors_origins: Vec<String>,
    /// How long a session lives after its creation or its last answer;
    /// none: forever.
    pub session_ttl: Option<Duration>,
    /// Most unexpired sessions stored at once; creating more is a `503`.
    pub max_sessions: usize,
    /// How long a computation's lease lasts without renewal (PostgreSQL).
    pub lease: Duration,
}

impl Settings {
    /// The expiry of a session touched now, in milliseconds since the epoch.
    pub fn expiry_from_now(&self) -> Option<i64> {
        self.session_ttl.map(|ttl| {
            now_millis().saturating_add(i64::try_from(ttl.as_millis()).unwrap_or(i64::MAX))
        })
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            body_limit: DEFAULT_BODY_LIMIT,
            request_timeout: Duration::from_secs(DEFAULT_REQUEST_TIMEOUT_SECS),
            computation_timeout: Duration::from_secs(DEFAULT_COMPUTATION_TIMEOUT_SECS),
            workers: default_workers(),
            budget: Budget::default(),
            limits: SizeLimits::default(),
            planner_cache: DEFAULT_PLANNER_CACHE,
            api_token: None,
            cors_origins: Vec::new(),
            session_ttl: Some(Duration::from_secs(DEFAULT_SESSION_TTL_SECS)),
            max_sessions: DEFAULT_MAX_SESSIONS,
            lease: Duration::from_secs(DEFAULT_LEASE_SECS),
        }
    }
}
