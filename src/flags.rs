//! The command line's flags of the service (`serve`, `mcp`) and of the
//! computation's budgets (also `analyze` and `solve`), each with its
//! environment variable and its default, and the settings they describe.

use std::net::SocketAddr;
use std::time::Duration;

use implicit_goals_core::budget::{
    DEFAULT_COMPUTATION_MEMORY, DEFAULT_EXACT_CANDIDATES, DEFAULT_KNOWLEDGE_STATES,
    DEFAULT_PRODUCT_STATES,
};
use implicit_goals_core::{Budget, SizeLimits};

use crate::runtime::logging::LogFormat;
use crate::settings::{
    default_workers, Settings, DEFAULT_ADDR, DEFAULT_BODY_LIMIT, DEFAULT_COMPUTATION_TIMEOUT_SECS,
    DEFAULT_DATABASE, DEFAULT_LEASE_SECS, DEFAULT_MAX_SESSIONS, DEFAULT_PLANNER_CACHE,
    DEFAULT_REQUEST_TIMEOUT_SECS, DEFAULT_SESSION_TTL_SECS,
};

/// `implicit-goals serve` options; every one can also come from the environment.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on.
    #[arg(long, env = "IMPLICIT_GOALS_ADDR", default_value = DEFAULT_ADDR)]
    pub addr: SocketAddr,
    /// The service's own options.
    #[command(flatten)]
    pub service: ServiceConfig,
    /// The operator's token (`Authorization: Bearer <token>`): every route.
    /// Without one, the service listens on loopback addresses only.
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
    #[arg(long, env = "DATABASE_URL", default_value = DEFAULT_DATABASE)]
    pub database: String,
    /// Concurrent computations (default: one per core).
    #[arg(long, env = "IMPLICIT_GOALS_WORKERS")]
    pub workers: Option<usize>,
    /// Largest request body in bytes.
    #[arg(long, env = "IMPLICIT_GOALS_BODY_LIMIT", default_value_t = DEFAULT_BODY_LIMIT)]
    pub body_limit: usize,
    /// Longest a request may take, in seconds.
    #[arg(long, env = "IMPLICIT_GOALS_REQUEST_TIMEOUT", default_value_t = DEFAULT_REQUEST_TIMEOUT_SECS)]
    pub request_timeout: u64,
    /// Longest one session's computation may take, in seconds.
    #[arg(long, env = "IMPLICIT_GOALS_COMPUTATION_TIMEOUT", default_value_t = DEFAULT_COMPUTATION_TIMEOUT_SECS)]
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
    #[arg(long, env = "IMPLICIT_GOALS_PLANNER_CACHE", default_value_t = DEFAULT_PLANNER_CACHE)]
    pub planner_cache: usize,
    /// Seconds a session lives after its creation or its last answer
    /// (0: forever); expired sessions are deleted. Scenarios and their
    /// sessions are study data: they never expire so.
    #[arg(long, env = "IMPLICIT_GOALS_SESSION_TTL", default_value_t = DEFAULT_SESSION_TTL_SECS)]
    pub session_ttl: u64,
    /// Most unexpired sessions stored at once; creating more is a 503.
    #[arg(long, env = "IMPLICIT_GOALS_MAX_SESSIONS", default_value_t = DEFAULT_MAX_SESSIONS)]
    pub max_sessions: usize,
    /// Seconds a computation's lease lasts without renewal, on PostgreSQL:
    /// a computation whose process died is taken over after this long.
    #[arg(long, env = "IMPLICIT_GOALS_LEASE", default_value_t = DEFAULT_LEASE_SECS, value_parser = clap::value_parser!(u64).range(1..))]
    pub lease: u64,
    /// Log format.
    #[arg(long, env = "IMPLICIT_GOALS_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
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
        default_value_t = DEFAULT_EXACT_CANDIDATES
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
        Settings {
            body_limit: self.body_limit,
            request_timeout: Duration::from_secs(self.request_timeout),
            computation_timeout: Duration::from_secs(self.computation_timeout),
            workers: self.workers.unwrap_or_else(default_workers).max(1),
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
