//! What can go wrong in the store: the database's own errors, and what the
//! store itself finds wrong with what the database answered.

/// A failed store operation.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database refused, failed or could not be reached.
    #[error(transparent)]
    Database(#[from] sqlx::Error),
    /// A value that cannot be stored or read back as the store wrote it.
    #[error("a stored value does not read back: {0}")]
    Encoding(#[from] serde_json::Error),
    /// A commit answered for another number of writes than it was given.
    #[error("{0}")]
    Miscounted(&'static str),
    /// A write's commit ended before it said what became of the write.
    #[error("{0}'s commit was abandoned")]
    Abandoned(&'static str),
}

impl From<sqlx::migrate::MigrateError> for StoreError {
    fn from(e: sqlx::migrate::MigrateError) -> Self {
        StoreError::Database(e.into())
    }
}

impl StoreError {
    /// Whether it is a moment's unavailability of the database (no
    /// connection in time, a dropped connection, a server shutting down or
    /// starting, a conflict to retry) rather than a fault.
    pub fn is_transient(&self) -> bool {
        let StoreError::Database(error) = self else {
            return false;
        };
        match error {
            sqlx::Error::PoolTimedOut
            | sqlx::Error::PoolClosed
            | sqlx::Error::Io(_)
            | sqlx::Error::WorkerCrashed => true,
            sqlx::Error::Database(e) => e.code().is_some_and(|code| {
                // PostgreSQL's SQLSTATE: connection exceptions (class 08),
                // admin/crash shutdown and "cannot connect now" (57P01..03),
                // too many connections, serialization failures and deadlocks.
                code.starts_with("08")
                    || matches!(
                        &*code,
                        "57P01" | "57P02" | "57P03" | "53300" | "40001" | "40P01"
                    )
            }),
            _ => false,
        }
    }

    /// Whether the database ended the transaction as a deadlock or a
    /// serialization failure, undoing all of it: it may simply run again.
    pub fn is_conflict(&self) -> bool {
        match self {
            StoreError::Database(sqlx::Error::Database(e)) => e
                .code()
                .is_some_and(|code| matches!(&*code, "40001" | "40P01")),
            _ => false,
        }
    }

    /// Whether a write failed on a reference to a row that is gone.
    pub fn is_foreign_key_violation(&self) -> bool {
        match self {
            // PostgreSQL's SQLSTATE, SQLite's extended result code.
            StoreError::Database(sqlx::Error::Database(e)) => e
                .code()
                .is_some_and(|code| code == "23503" || code == "787"),
            _ => false,
        }
    }
}

/// Runs `transaction` again, a few times, while the database ends it as a
/// conflict ([`StoreError::is_conflict`]): transactions that move the same
/// tallies may meet in a cycle of waits, and PostgreSQL then undoes one.
pub(super) async fn retrying_conflicts<T, F, Fut>(mut transaction: F) -> Result<T, StoreError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, StoreError>>,
{
    for _ in 0..4 {
        match transaction().await {
            Err(e) if e.is_conflict() => continue,
            done => return done,
        }
    }
    transaction().await
}
