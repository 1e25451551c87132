//! `GET /v1/sessions/{id}/events` and `GET /v1/scenarios/{id}/events`
//! (docs/api.md, Events): the changes of a session or a scenario as
//! Server-Sent Events. One event with the current state on connect, then
//! one per change, each woken by the session's change notifications (never
//! by polling the store); the stream ends after `outcome`, `failed` or
//! `expired`, or when the service shuts down. A scenario's changes are
//! coalesced, a few events a second at most, and its followers share
//! each read.

use std::convert::Infallible;
use std::sync::{Arc, LazyLock};
use std::time::{Duration, Instant};

use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use futures_util::stream::{self, Stream};
use serde_json::{json, Value};
use tokio::sync::watch;

use crate::live::latest::Announced;
use crate::operations::{scenario_snapshot, snapshot, SessionId};
use crate::problem::Problem;
use crate::state::AppState;
use crate::views::body::SessionBody;
use crate::views::scenario::ScenarioBody;
use crate::views::status::Status;

/// How often a comment keeps an idle stream open.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// The event a session's state is announced by: its name and data.
fn event_of(body: &SessionBody) -> (&'static str, Value) {
    let (name, data) = match body.status {
        Status::Queued | Status::Computing => ("progress", serde_json::to_value(body.progress)),
        Status::AwaitingAnswer => ("query", serde_json::to_value(&body.next_query)),
        Status::Finished => ("outcome", serde_json::to_value(&body.outcome)),
        Status::Failed => ("failed", Ok(json!({"failure": body.failure}))),
        Status::Abandoned => ("abandoned", Ok(json!({}))),
    };
    (name, data.expect("a body part serializes"))
}

/// The event a scenario's state is announced by: `progress` while it
/// computes, then `scenario` (its body) on every change of its stats or
/// prior, or `failed`.
fn scenario_event_of(body: &ScenarioBody) -> (&'static str, Value) {
    let (name, data) = match body.status {
        Status::Queued | Status::Computing => ("progress", serde_json::to_value(body.progress)),
        Status::AwaitingAnswer | Status::Finished => ("scenario", serde_json::to_value(body)),
        Status::Failed | Status::Abandoned => ("failed", Ok(json!({"failure": body.failure}))),
    };
    (name, data.expect("a body part serializes"))
}

/// What a stream announces: a session's or a scenario's changes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Source {
    Session,
    Scenario,
}

/// The time between the ticks at which a scenario's followers read it
/// after an event: the changes in between are sent as one, the state
/// after them, however many followers and changes there are.
const SCENARIO_EVENT_GAP: Duration = Duration::from_millis(250);

/// The first tick after `instant`: ticks are [`SCENARIO_EVENT_GAP`] apart
/// from the process's first, so every follower of a scenario reads it at
/// the same moments, and shares each read.
fn tick_after(instant: Instant) -> Instant {
    static FIRST: LazyLock<Instant> = LazyLock::new(Instant::now);
    let gap = SCENARIO_EVENT_GAP.as_nanos();
    let ticks = instant.saturating_duration_since(*FIRST).as_nanos() / gap + 1;
    *FIRST + Duration::from_nanos((ticks * gap) as u64)
}

/// The current event of `id`. A scenario's is shared by its followers
/// woken by the same change: `counter` at `count`, taken before reading.
async fn current(
    state: &AppState,
    source: Source,
    id: &SessionId,
    counter: Option<(&watch::Receiver<u64>, u64)>,
) -> Result<Arc<Announced>, Problem> {
    Ok(match source {
        Source::Session => {
            let now = snapshot(state, id).await?;
            let (name, data) = event_of(&now.body);
            Arc::new((name, Arc::from(data.to_string()), now.body.expires_at))
        }
        Source::Scenario => {
            let read = async {
                let now = scenario_snapshot(state, id, false).await?;
                let (name, data) = scenario_event_of(&now.body);
                Ok::<_, Problem>(Arc::new((
                    name,
                    Arc::from(data.to_string()),
                    now.body.expires_at,
                )))
            };
            match counter {
                Some((counter, count)) => {
                    let latest = &state.live.latest_events;
                    latest
                        .get_or_read(id.as_str(), counter, count, read)
                        .await?
                }
                None => read.await?,
            }
        }
    })
}

/// The stream's state between events.
struct Feed {
    state: AppState,
    id: SessionId,
    /// The next event's id.
    next_id: u64,
    /// The last event sent, not to send it twice.
    last: Option<(&'static str, Arc<str>)>,
    source: Source,
    /// The event read before the stream began (a 404 came as a problem).
    first: Option<Arc<Announced>>,
    changes: Option<watch::Receiver<u64>>,
    /// When the last event was sent.
    sent_at: Option<Instant>,
    ended: bool,
}

/// How long until an RFC 3339 instant (a little after, so the store sees
/// it passed).
fn until(rfc3339: &str) -> Option<Duration> {
    let at = time::OffsetDateTime::parse(rfc3339, &time::format_description::well_known::Rfc3339)
        .ok()?;
    let left = at - time::OffsetDateTime::now_utc();
    Some(Duration::try_from(left).unwrap_or_default() + Duration::from_millis(20))
}

impl Feed {
    async fn next(mut self) -> Option<(Result<Event, Infallible>, Feed)> {
        if self.ended {
            return None;
        }
        loop {
            // Subscribed before reading, so a change in between still wakes.
            let mut changes = match self.changes.take() {
                Some(changes) => changes,
                None => self.state.live.changes.watch(self.id.as_str()),
            };
            // A scenario's changes until the next tick after an event are
            // read as one.
            if let (Source::Scenario, Some(sent_at)) = (self.source, self.sent_at) {
                tokio::select! {
                    _ = tokio::time::sleep_until(tick_after(sent_at).into()) => {}
                    _ = self.state.shutdown.cancelled() => return None,
                }
            }
            let count = *changes.borrow_and_update();
            let now = match self.first.take() {
                Some(first) => Ok(first),
                None => current(&self.state, self.source, &self.id, Some((&changes, count))).await,
            };
            let (name, data, expires_at) = match now {
                Ok(event) => event.as_ref().clone(),
                Err(e) if e.status() == StatusCode::NOT_FOUND => ("expired", Arc::from("{}"), None),
                // The store failed: end here; the client reconnects.
                Err(_) => return None,
            };
            if self.last.as_ref() != Some(&(name, data.clone())) {
                self.ended = matches!(name, "outcome" | "failed" | "expired" | "abandoned");
                let event = Event::default()
                    .event(name)
                    .id(self.next_id.to_string())
                    .data(&*data);
                self.next_id += 1;
                self.last = Some((name, data));
                self.changes = Some(changes);
                self.sent_at = Some(Instant::now());
                return Some((Ok(event), self));
            }
            let expiry = expires_at.as_deref().and_then(until);
            tokio::select! {
                changed = changes.changed() => {
                    // A dropped sender (the session was deleted) wakes too.
                    self.changes = changed.is_ok().then_some(changes);
                }
                _ = tokio::time::sleep(expiry.unwrap_or(Duration::MAX)), if expiry.is_some() => {}
                _ = self.state.shutdown.cancelled() => return None,
            }
        }
    }
}

/// `GET /v1/sessions/{id}/events`; `Last-Event-ID` resumes the numbering
/// (the current state is sent again).
pub async fn events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, Problem> {
    stream_of(state, Source::Session, id, &headers).await
}

/// `GET /v1/scenarios/{id}/events`, as a session's.
pub async fn scenario_events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, Problem> {
    stream_of(state, Source::Scenario, id, &headers).await
}

async fn stream_of(
    state: AppState,
    source: Source,
    id: String,
    headers: &HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, Problem> {
    let id = SessionId::parse(&id)?;
    let first = current(&state, source, &id, None).await?;
    let resumed = headers
        .get("last-event-id")
        .and_then(|value| value.to_str().ok())
        .and_then(|value| value.trim().parse::<u64>().ok());
    let feed = Feed {
        state,
        id,
        next_id: resumed.map_or(1, |last| last.saturating_add(1)),
        last: None,
        source,
        first: Some(first),
        changes: None,
        sent_at: None,
        ended: false,
    };
    let stream = stream::unfold(feed, Feed::next);
    Ok(Sse::new(stream).keep_alive(KeepAlive::new().interval(KEEP_ALIVE)))
}
