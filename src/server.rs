//! Booting the service: configuration, the store, the worker, the listener,
//! and a graceful shutdown on SIGINT/SIGTERM.

use std::future::Future;
use std::net::SocketAddr;
use std::time::Duration;

use tokio::net::TcpListener;
use tracing::info;

use crate::app::{AppState, Settings};
use crate::store::{Store, StoreOptions};
use implicit_goals_core::analysis::{
    DEFAULT_COMPUTATION_MEMORY, DEFAULT_KNOWLEDGE_STATES, DEFAULT_PRODUCT_STATES,
};
use implicit_goals_core::{Budget, SizeLimits};

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines, coloured only on a terminal.
    Text,
    /// One JSON object per line.
    Json,
}

/// `implicit-goals serve` options; every one can also come from the environment.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on.
    #[arg(long, env = "IMPLICIT_GOALS_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// The service's own options.
    #[command(flatten)]
    pub service: ServiceConfig,
    /// Require `Authorization: Bearer <token>` on every `/v1` route.
    #[arg(long, env = "IMPLICIT_GOALS_API_TOKEN", hide_env_values = true)]
    pub api_token: Option<String>,
    /// Origins allowed to call the API from a browser (comma-separated).
    #[arg(long, env = "IMPLICIT_GOALS_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
}

/// The options of the service itself, shared by `serve` and `mcp`; every
/// one can also come from the environment.
#[derive(Debug, Clone, clap::Args)]
pub struct ServiceConfig {
    /// Database URL: `sqlite://FILE` (created if missing; one process) or
    /// `postgres://…` (any number of processes on one database).
    #[arg(
        long,
        env = "DATABASE_URL",
        default_value = "sqlite://implicit-goals.db"
    )]
    pub database: String,
    /// Concurrent computations (default: one per core).
    #[arg(long, env = "IMPLICIT_GOALS_WORKERS")]
    pub workers: Option<usize>,
    /// Largest request body in bytes.
    #[arg(long, env = "IMPLICIT_GOALS_BODY_LIMIT", default_value_t = 16 * 1024 * 1024)]
    pub body_limit: usize,
    /// Longest a request may take, in seconds.
    #[arg(long, env = "IMPLICIT_GOALS_REQUEST_TIMEOUT", default_value_t = 30)]
    pub request_timeout: u64,
    /// Longest one session's computation may take, in seconds.
    #[arg(
        long,
        env = "IMPLICIT_GOALS_COMPUTATION_TIMEOUT",
        default_value_t = 300
    )]
    pub computation_timeout: u64,
    /// Budgets of one computation.
    #[command(flatten)]
    pub budget: BudgetConfig,
    /// States per model (grid cells included).
    #[arg(long, env = "IMPLICIT_GOALS_MAX_STATES", default_value_t = SizeLimits::default().states)]
    pub max_states: usize,
    /// Transitions per tabular model.
    #[arg(long, env = "IMPLICIT_GOALS_MAX_TRANSITIONS", default_value_t = SizeLimits::default().transitions)]
    pub max_transitions: usize,
    /// Outcomes per transition.
    #[arg(long, env = "IMPLICIT_GOALS_MAX_OUTCOMES", default_value_t = SizeLimits::default().outcomes)]
    pub max_outcomes: usize,
    /// Human models per request.
    #[arg(long, env = "IMPLICIT_GOALS_MAX_HUMANS", default_value_t = SizeLimits::default().humans)]
    pub max_humans: usize,
    /// Bytes of one text of another tool's model form (a DRN file, a
    /// PRISM `.tra`, `.lab` or `.sta`).
    #[arg(long, env = "IMPLICIT_GOALS_MAX_IMPORT_BYTES", default_value_t = SizeLimits::default().import_bytes)]
    pub max_import_bytes: usize,
    /// Planners of live sessions kept in memory (others are rebuilt from
    /// the store on their next answer).
    #[arg(long, env = "IMPLICIT_GOALS_PLANNER_CACHE", default_value_t = 64)]
    pub planner_cache: usize,
    /// Seconds a session lives after its creation or its last answer
    /// (0: forever); expired sessions are deleted.
    #[arg(long, env = "IMPLICIT_GOALS_SESSION_TTL", default_value_t = 7 * 24 * 3600)]
    pub session_ttl: u64,
    /// Most unexpired sessions stored at once; creating more is a 503.
    #[arg(long, env = "IMPLICIT_GOALS_MAX_SESSIONS", default_value_t = 100_000)]
    pub max_sessions: usize,
    /// Seconds a computation's lease lasts without renewal, on PostgreSQL:
    /// a computation whose process died is taken over after this long.
    #[arg(long, env = "IMPLICIT_GOALS_LEASE", default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..))]
    pub lease: u64,
    /// Log format.
    #[arg(
        long,
        env = "IMPLICIT_GOALS_LOG_FORMAT",
        value_enum,
        default_value = "text"
    )]
    pub log_format: LogFormat,
}

/// The budgets of one computation, as flags (shared by `serve`, `analyze`
/// and `solve`, so that all of them give the same bodies). Their words are
/// explained in docs/glossary.md; the help says what happens at each limit.
#[derive(Debug, Clone, clap::Args)]
pub struct BudgetConfig {
    /// Memory one session's computation may use, in bytes.
    ///
    /// The product-state and knowledge-state budgets below are lowered to
    /// fit in it (about 220 bytes a product state, 64 a knowledge state).
    /// Whether a set of subgoals can be had at all is never guessed: that
    /// test may use this much memory, and past it a set counts as
    /// achievable only where an ordered policy (see --max-product-states)
    /// shows it is. A computation that still needs more fails, and the
    /// session's `failure` says why.
    #[arg(
        long,
        env = "IMPLICIT_GOALS_MAX_COMPUTATION_MEMORY",
        default_value_t = DEFAULT_COMPUTATION_MEMORY
    )]
    pub max_computation_memory: usize,
    /// Largest product model for an exact value: robot states × the sets of
    /// subgoals visited so far.
    ///
    /// A set of subgoals whose product model would be larger gets an
    /// ordered policy instead: one that visits the subgoals in a fixed
    /// order the service picks. Its value is exact for that policy but may
    /// be below the best one, and the answer says so with
    /// `value_exact: false`. Whether the set can be had at all is still
    /// decided exactly (within --max-computation-memory).
    #[arg(
        long,
        env = "IMPLICIT_GOALS_MAX_PRODUCT_STATES",
        default_value_t = DEFAULT_PRODUCT_STATES
    )]
    pub max_product_states: usize,
    /// Most knowledge states (combinations of yes and no answers so far)
    /// the search for the fewest questions may remember.
    ///
    /// Past a tenth of it, with the default costs and priors, the search
    /// asks first about candidates that cannot be had with what was
    /// confirmed: the expected number of questions stays the fewest, only
    /// ties may fall differently. Past all of it, the questions come from a
    /// declared approximation: each is the best one if the later ones were
    /// asked in a fixed order, the expected costs are then an upper bound,
    /// and the session's `warnings` says so.
    #[arg(
        long,
        env = "IMPLICIT_GOALS_MAX_KNOWLEDGE_STATES",
        default_value_t = DEFAULT_KNOWLEDGE_STATES
    )]
    pub max_knowledge_states: usize,
    /// Most open candidates (those whose answer can still change the
    /// outcome) for which the fewest questions are searched exactly.
    ///
    /// With more, the questions come from the declared approximation (see
    /// --max-knowledge-states), and the session's `warnings` says so.
    #[arg(
        long,
        env = "IMPLICIT_GOALS_MAX_EXACT_CANDIDATES",
        default_value_t = 40
    )]
    pub max_exact_candidates: usize,
}

impl BudgetConfig {
    /// The budget these flags describe, cut to the memory bound.
    pub fn budget(&self) -> Budget {
        Budget {
            product_states: self.max_product_states,
            chain_states: usize::MAX,
            knowledge_states: self.max_knowledge_states,
            deadline: None,
            exact_candidates: self.max_exact_candidates,
        }
        .within_memory(self.max_computation_memory)
    }
}

impl ServiceConfig {
    /// The settings these options describe.
    pub fn settings(&self) -> Settings {
        let defaults = Settings::default();
        Settings {
            body_limit: self.body_limit,
            request_timeout: Duration::from_secs(self.request_timeout),
            computation_timeout: Duration::from_secs(self.computation_timeout),
            workers: self.workers.unwrap_or(defaults.workers).max(1),
            budget: self.budget.budget(),
            limits: SizeLimits {
                states: self.max_states,
                transitions: self.max_transitions,
                outcomes: self.max_outcomes,
                humans: self.max_humans,
                import_bytes: self.max_import_bytes,
            },
            planner_cache: self.planner_cache,
            api_token: None,
            cors_origins: Vec::new(),
            session_ttl: (self.session_ttl > 0).then(|| Duration::from_secs(self.session_ttl)),
            max_sessions: self.max_sessions,
            lease: Duration::from_secs(self.lease),
        }
    }
}

impl ServeConfig {
    /// The settings these options describe.
    pub fn settings(&self) -> Settings {
        Settings {
            api_token: self.api_token.clone().filter(|t| !t.is_empty()),
            cors_origins: self.cors_origins.clone(),
            ..self.service.settings()
        }
    }
}

/// Where log lines go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogOutput {
    /// Standard output (`serve`).
    Stdout,
    /// Standard error (`mcp`, whose standard output carries the protocol).
    Stderr,
}

/// Whether log lines to `output` may carry colours: only on a terminal
/// (a file or a pipe gets plain text), and never with `NO_COLOR` set.
fn colours(output: LogOutput) -> bool {
    use std::io::IsTerminal;
    let terminal = match output {
        LogOutput::Stdout => std::io::stdout().is_terminal(),
        LogOutput::Stderr => std::io::stderr().is_terminal(),
    };
    let no_color = std::env::var_os("NO_COLOR").is_some_and(|value| !value.is_empty());
    terminal && !no_color
}

/// Installs the global tracing subscriber (`RUST_LOG` filters, default `info`).
pub fn init_logging(format: LogFormat, output: LogOutput) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(colours(output));
    let _ = match (format, output) {
        (LogFormat::Text, LogOutput::Stdout) => builder.try_init(),
        (LogFormat::Json, LogOutput::Stdout) => builder.json().try_init(),
        (LogFormat::Text, LogOutput::Stderr) => builder.with_writer(std::io::stderr).try_init(),
        (LogFormat::Json, LogOutput::Stderr) => {
            builder.json().with_writer(std::io::stderr).try_init()
        }
    };
}

/// Why the service could not start or stopped badly.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The database could not be opened or migrated.
    #[error("cannot open the database {url}: {source}")]
    Database {
        /// Its URL.
        url: String,
        /// Why.
        source: sqlx::Error,
    },
    /// Another process serves this database.
    #[error("the database {path} is in use by another implicit-goals process (lock file {path}.lock); stop it first")]
    InUse {
        /// The database file.
        path: String,
    },
    /// The MCP connection could not start.
    #[error("cannot start the MCP server: {0}")]
    Mcp(String),
    /// Listening or serving failed.
    #[error("cannot serve: {0}")]
    Io(#[from] std::io::Error),
}

/// The file behind a `sqlite:` URL, if it names one.
fn database_file(url: &str) -> Option<&str> {
    let rest = url.strip_prefix("sqlite:")?;
    let rest = rest.strip_prefix("//").unwrap_or(rest);
    let path = rest.split('?').next().unwrap_or(rest);
    (!path.is_empty() && !path.starts_with(':')).then_some(path)
}

/// Takes the exclusive lock that keeps a second process off the same
/// database file; held as long as the returned file lives.
fn lock_database(url: &str) -> Result<Option<std::fs::File>, ServeError> {
    let Some(path) = database_file(url) else {
        return Ok(None);
    };
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(format!("{path}.lock"))?;
    match file.try_lock() {
        Ok(()) => Ok(Some(file)),
        Err(std::fs::TryLockError::WouldBlock) => Err(ServeError::InUse {
            path: path.to_owned(),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(e.into()),
    }
}

/// A database URL fit for logs: without its password.
pub fn redacted(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_owned();
    };
    let Some((credentials, host)) = rest.split_once('@') else {
        return url.to_owned();
    };
    match credentials.split_once(':') {
        Some((user, _)) => format!("{scheme}://{user}:***@{host}"),
        None => url.to_owned(),
    }
}

/// Opens the store and builds the state. On SQLite: takes the lock file
/// and puts the computations of the last stop back in the queue. On
/// PostgreSQL: neither (other processes share the database; a dead one's
/// computations come back when their leases run out).
pub async fn prepare(settings: Settings, database: &str) -> Result<AppState, ServeError> {
    let database_error = |source| ServeError::Database {
        url: redacted(database),
        source,
    };
    let lock = lock_database(database)?;
    let options = StoreOptions {
        lease: settings.lease,
    };
    let store = Store::connect(database, options)
        .await
        .map_err(database_error)?;
    if store.leases() {
        info!(
            lease_s = settings.lease.as_secs_f64(),
            "on PostgreSQL: shared with other processes, no lock file, computations leased"
        );
    }
    let requeued = store.requeue_interrupted().await.map_err(database_error)?;
    if requeued > 0 {
        info!(
            sessions = requeued,
            "computations interrupted by the last stop are queued again"
        );
    }
    let mut state = AppState::new(settings, store);
    state.database_lock = lock.map(std::sync::Arc::new);
    Ok(state)
}

/// The tasks that run beside every face: the worker that computes queued
/// sessions, the sweeper of expired ones, and the relay of other processes'
/// changes.
pub struct Background {
    state: AppState,
    worker: tokio::task::JoinHandle<()>,
    sweeper: tokio::task::JoinHandle<()>,
    relay: tokio::task::JoinHandle<()>,
}

impl Background {
    /// Starts them over `state`.
    pub fn start(state: &AppState) -> Self {
        Background {
            state: state.clone(),
            worker: tokio::spawn(crate::worker::run(state.clone())),
            sweeper: tokio::spawn(crate::expiry::run(state.clone())),
            relay: tokio::spawn(crate::changes::run(state.clone())),
        }
    }

    /// Stops them, lets the worker store its state, and closes the store.
    pub async fn stop(self) {
        self.state.shutdown.cancel();
        let _ = self.worker.await;
        let _ = self.sweeper.await;
        let _ = self.relay.await;
        self.state.store.close().await;
        info!("stopped");
    }
}

/// Serves on `listener` until `shutdown` resolves, then lets in-flight
/// requests finish and the worker store its state before returning.
pub async fn serve(
    state: AppState,
    listener: TcpListener,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), ServeError> {
    let background = Background::start(&state);
    let app = crate::api::router(state.clone());
    info!(addr = %listener.local_addr()?, "listening");
    let token = state.shutdown.clone();
    axum::serve(listener, app)
        .with_graceful_shutdown(async move {
            shutdown.await;
            token.cancel();
        })
        .await?;
    background.stop().await;
    Ok(())
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let interrupt = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = interrupt => {},
        _ = terminate => {},
    }
    info!("shutdown requested");
}

/// `implicit-goals serve`.
pub async fn run(config: ServeConfig) -> Result<(), ServeError> {
    init_logging(config.service.log_format, LogOutput::Stdout);
    let state = prepare(config.settings(), &config.service.database).await?;
    let listener = TcpListener::bind(config.addr).await?;
    serve(state, listener, shutdown_signal()).await
}

#[cfg(test)]
mod tests {
    use super::database_file;

    #[test]
    fn database_files_of_urls() {
        assert_eq!(
            database_file("sqlite://implicit-goals.db"),
            Some("implicit-goals.db")
        );
        assert_eq!(
            database_file("sqlite:///data/x.db?mode=rwc"),
            Some("/data/x.db")
        );
        assert_eq!(database_file("sqlite:x.db"), Some("x.db"));
        assert_eq!(database_file("sqlite::memory:"), None);
        assert_eq!(database_file("postgres://x"), None);
    }
}
