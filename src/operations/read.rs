//! Reading a session now or once it settles: a snapshot with its entity
//! tag, and the hold that waits for the session's changes (docs/api.md,
//! Waiting).

use super::ids::SessionId;
use std::time::Duration;

use super::body::body_of;
use super::load::load;
use crate::entity_tags::entity_tag;
use crate::problem::Problem;
use crate::state::AppState;
use crate::views::body::SessionBody;
use crate::views::status::Status;

/// The longest wait a client may ask for, in seconds (docs/api.md, Waiting).
pub const MAX_WAIT_SECS: f64 = 25.0;

/// A session body as sent, with its entity tag.
pub struct Snapshot {
    /// The body.
    pub body: SessionBody,
    /// Its JSON.
    pub bytes: Vec<u8>,
    /// Its entity tag.
    pub tag: String,
}

/// The session now.
pub async fn snapshot(state: &AppState, id: &SessionId) -> Result<Snapshot, Problem> {
    let (row, answers) = load(state, id).await?;
    let body = body_of(state, &row, &answers, None).await?;
    let bytes = serde_json::to_vec(&body).expect("the body serializes");
    let tag = entity_tag(&bytes);
    Ok(Snapshot { body, bytes, tag })
}

/// The session once `settled` holds for it, or once `wait` is over (or the
/// service shuts down). Woken by the session's changes, never by polling.
pub async fn hold(
    state: &AppState,
    id: &SessionId,
    wait: Duration,
    settled: impl Fn(&Snapshot) -> bool,
) -> Result<Snapshot, Problem> {
    hold_for(state, id.as_str(), wait, || snapshot(state, id), settled).await
}

/// What `take` reads of the session or scenario `id` once `settled` holds
/// of it, or once `wait` is over (or the service shuts down). Woken by its
/// changes, never by polling.
pub(super) async fn hold_for<T, F>(
    state: &AppState,
    id: &str,
    wait: Duration,
    take: impl Fn() -> F,
    settled: impl Fn(&T) -> bool,
) -> Result<T, Problem>
where
    F: std::future::Future<Output = Result<T, Problem>>,
{
    if wait.is_zero() {
        return take().await;
    }
    let deadline = tokio::time::Instant::now() + wait;
    loop {
        // Subscribed before reading, so a change in between still wakes.
        let mut changes = state.live.changes.watch(id);
        let now = take().await?;
        if settled(&now) || tokio::time::Instant::now() >= deadline {
            return Ok(now);
        }
        // Nothing of it is kept while held: thousands may wait.
        drop(now);
        tokio::select! {
            _ = changes.changed() => {}
            _ = tokio::time::sleep_until(deadline) => {}
            _ = state.shutdown.cancelled() => return take().await,
        }
    }
}

/// Whether a session's computation has not ended yet.
pub fn is_computing(status: Status) -> bool {
    matches!(status, Status::Queued | Status::Computing)
}

/// The session, held up to `wait` while it computes.
pub async fn session(
    state: &AppState,
    id: &SessionId,
    wait: Duration,
) -> Result<SessionBody, Problem> {
    let now = hold(state, id, wait, |now| !is_computing(now.body.status)).await?;
    Ok(now.body)
}
