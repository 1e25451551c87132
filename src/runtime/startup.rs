//! Start-up: opening the store, the lock that keeps a second process off
//! a SQLite file, putting interrupted computations back in the queue, and
//! the state every face then shares.

use tracing::info;

use crate::settings::Settings;
use crate::state::AppState;
use crate::store::{Store, StoreOptions};

/// Why the service could not start or stopped badly.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The database could not be opened or migrated.
    #[error("cannot open the database {url}: {source}")]
    Database {
        /// Its URL.
        url: String,
        /// Why.
        source: crate::store::StoreError,
    },
    /// Another process serves this database.
    #[error("the database {path} is in use by another implicit-goals process (lock file {path}.lock); stop it first")]
    InUse {
        /// The database file.
        path: String,
    },
    /// Asked to listen beyond this machine without a token.
    #[error(
        "refusing to listen on {addr} without an API token: anyone who can reach it could read \
         and delete every session and study. Give a token with --api-token or \
         IMPLICIT_GOALS_API_TOKEN (for example IMPLICIT_GOALS_API_TOKEN=$(openssl rand -hex 32)), \
         or listen on a loopback address such as --addr 127.0.0.1:8080"
    )]
    Exposed {
        /// The address asked for.
        addr: std::net::SocketAddr,
    },
    /// The MCP connection could not start.
    #[error("cannot start the MCP server: {0}")]
    Mcp(String),
    /// Listening or serving failed.
    #[error("cannot serve: {0}")]
    Io(#[from] std::io::Error),
}

/// Refuses an address beyond this machine unless the service has a token
/// (as Redis's protected mode does): without one, whoever reaches the
/// service is its operator.
pub fn check_exposure(addr: std::net::SocketAddr, token: Option<&str>) -> Result<(), ServeError> {
    if addr.ip().is_loopback() || token.is_some() {
        Ok(())
    } else {
        Err(ServeError::Exposed { addr })
    }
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
