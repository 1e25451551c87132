//! Running CPU-bound work (parsing, the planning core) off the async
//! threads, inside the caller's tracing span so that its logs keep the
//! request id or session.

/// Runs `work` on the blocking pool in the current span.
pub async fn run_blocking<T, F>(work: F) -> Result<T, tokio::task::JoinError>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let span = tracing::Span::current();
    tokio::task::spawn_blocking(move || span.in_scope(work)).await
}
