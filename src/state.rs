//! The state every face, worker and background task shares: the settings,
//! the store, the live sessions, the worker's wake-up and the shutdown
//! signal.

use std::sync::Arc;

use tokio::sync::Notify;
use tokio_util::sync::CancellationToken;

use crate::join_limits::JoinLimits;
use crate::key_cache::KeyCache;
use crate::live::versions::Versions;
use crate::live::Live;
use crate::settings::Settings;
use crate::store::Store;

/// Everything a handler or worker needs.
#[derive(Clone)]
pub struct AppState {
    /// Settings.
    pub settings: Arc<Settings>,
    /// The database.
    pub store: Store,
    /// In-memory state of live sessions.
    pub live: Arc<Live>,
    /// The planners of scenario versions.
    pub versions: Arc<Versions>,
    /// How fast each scenario's join key joins.
    pub joins: Arc<JoinLimits>,
    /// The keys looked up lately.
    pub keys: Arc<KeyCache>,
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
            live: Arc::new(Live::new(settings.planner_cache)),
            versions: Arc::new(Versions::new(settings.planner_cache)),
            settings: Arc::new(settings),
            store,
            joins: Arc::default(),
            keys: Arc::default(),
            wake: Arc::new(Notify::new()),
            shutdown: CancellationToken::new(),
            database_lock: None,
        }
    }
}
