//! Shared state of the running service: settings, the store, and what is
//! kept in memory for live sessions (planners, progress, per-session locks).

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::Notify;
use tokio_util::sync::CancellationToken;

use crate::planning::{Budget, Planner};
use crate::request::parse_session_request;
use crate::session::Progress;
use crate::store::{SessionRow, Store};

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
    pub limits: crate::planning::Limits,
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
}

impl Settings {
    /// The expiry of a session touched now, in milliseconds since the epoch.
    pub fn expiry_from_now(&self) -> Option<i64> {
        self.session_ttl.map(|ttl| {
            crate::store::now_millis()
                .saturating_add(i64::try_from(ttl.as_millis()).unwrap_or(i64::MAX))
        })
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            body_limit: 16 * 1024 * 1024,
            request_timeout: Duration::from_secs(30),
            computation_timeout: Duration::from_secs(300),
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            budget: Budget::default(),
            limits: crate::planning::Limits::default(),
            planner_cache: 64,
            api_token: None,
            cors_origins: Vec::new(),
            session_ttl: Some(Duration::from_secs(7 * 24 * 3600)),
            max_sessions: 100_000,
        }
    }
}

/// Everything a handler or worker needs.
#[derive(Clone)]
pub struct AppState {
    /// Settings.
    pub settings: Arc<Settings>,
    /// The database.
    pub store: Store,
    /// In-memory state of live sessions.
    pub live: Arc<Live>,
    /// Wakes the worker when a session is queued.
    pub wake: Arc<Notify>,
    /// Cancelled at shutdown.
    pub shutdown: CancellationToken,
    /// The lock on the database file, held while the service runs.
    pub database_lock: Option<Arc<std::fs::File>>,
}

impl AppState {
    /// State over an opened store.
    pub fn new(settings: Settings, store: Store) -> Self {
        AppState {
            settings: Arc::new(settings),
            store,
            live: Arc::new(Live::default()),
            wake: Arc::new(Notify::new()),
            shutdown: CancellationToken::new(),
            database_lock: None,
        }
    }
}

/// A planner shared between requests of one session.
pub type SharedPlanner = Arc<Mutex<Planner>>;

/// In-memory state; all of it can be rebuilt from the store.
#[derive(Default)]
pub struct Live {
    planners: Mutex<HashMap<String, SharedPlanner>>,
    locks: Mutex<HashMap<String, Arc<tokio::sync::Mutex<()>>>>,
    progress: Mutex<HashMap<String, Progress>>,
    deleted: Mutex<HashSet<String>>,
}

impl Live {
    /// The lock that serializes answers to one session.
    pub fn session_lock(&self, id: &str) -> Arc<tokio::sync::Mutex<()>> {
        let mut locks = self.locks.lock().expect("lock table");
        locks.entry(id.to_owned()).or_default().clone()
    }

    /// Records progress of a computation.
    pub fn set_progress(&self, id: &str, progress: Progress) {
        self.progress
            .lock()
            .expect("progress table")
            .insert(id.to_owned(), progress);
    }

    /// Progress of a running computation.
    pub fn progress(&self, id: &str) -> Option<Progress> {
        self.progress
            .lock()
            .expect("progress table")
            .get(id)
            .copied()
    }

    /// Forgets a finished computation's progress (the store has it now).
    pub fn clear_progress(&self, id: &str) {
        self.progress.lock().expect("progress table").remove(id);
    }

    /// Keeps a planner for later answers, evicting another when full.
    pub fn keep_planner(&self, id: &str, planner: Planner, capacity: usize) -> SharedPlanner {
        let shared = Arc::new(Mutex::new(planner));
        let mut planners = self.planners.lock().expect("planner cache");
        if planners.len() >= capacity.max(1) {
            if let Some(victim) = planners.keys().next().cloned() {
                planners.remove(&victim);
            }
        }
        planners.insert(id.to_owned(), shared.clone());
        shared
    }

    /// The cached planner of a session.
    pub fn planner(&self, id: &str) -> Option<SharedPlanner> {
        self.planners
            .lock()
            .expect("planner cache")
            .get(id)
            .cloned()
    }

    /// Forgets everything about a deleted session; a running computation
    /// sees [`Live::is_deleted`] and stops.
    pub fn forget(&self, id: &str) {
        self.planners.lock().expect("planner cache").remove(id);
        self.locks.lock().expect("lock table").remove(id);
        self.progress.lock().expect("progress table").remove(id);
        self.deleted
            .lock()
            .expect("deleted set")
            .insert(id.to_owned());
    }

    /// Whether a session was deleted while computing.
    pub fn is_deleted(&self, id: &str) -> bool {
        self.deleted.lock().expect("deleted set").contains(id)
    }

    /// Clears the deleted mark once its computation is gone.
    pub fn clear_deleted(&self, id: &str) {
        self.deleted.lock().expect("deleted set").remove(id);
    }
}

/// Why a stored session cannot be brought back into memory.
#[derive(Debug, thiserror::Error)]
#[error("stored session {id} cannot be restored: {reason}")]
pub struct RestoreError {
    /// The session.
    pub id: String,
    /// Why.
    pub reason: String,
}

/// Rebuilds a planner from a stored, computed session: the request is
/// validated again, the analysis is read back, nothing is recomputed.
pub fn restore_planner(row: &SessionRow, budget: Budget) -> Result<Planner, RestoreError> {
    let fail = |reason: String| RestoreError {
        id: row.id.clone(),
        reason,
    };
    let (_, problem) =
        parse_session_request(row.request.as_bytes(), &crate::planning::Limits::NONE)
            .map_err(|e| fail(format!("the stored request no longer validates: {e:?}")))?;
    let analysis = row
        .analysis
        .as_deref()
        .ok_or_else(|| fail("no analysis stored".into()))?;
    let analysis = serde_json::from_str(analysis).map_err(|e| fail(e.to_string()))?;
    Ok(Planner::restore(problem, analysis, budget))
}
