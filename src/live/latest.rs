//! The latest event of each scenario someone follows, shared by its
//! followers: every follower wakes on the same change, and the first to
//! read the scenario after it reads it for all of them. An event is
//! reused only by a follower of the same change counter at the same count,
//! so a follower never gets an event older than the change that woke it.

use std::sync::{Arc, Mutex};

use tokio::sync::watch;

use crate::lru::Lru;

/// Scenarios whose latest events are kept.
const KEPT: usize = 256;

/// An event as its stream sends it: its name, its data as JSON text (made
/// once for all the followers) and the expiry of what it announces.
pub type Announced = (&'static str, Arc<str>, Option<String>);

struct Latest {
    /// A receiver of the counter the event was read at, to tell it from
    /// a counter of the same id made after the old one was dropped.
    counter: watch::Receiver<u64>,
    /// The count it was read at.
    count: u64,
    event: Arc<Announced>,
}

/// The latest events, by scenario id.
pub struct LatestEvents {
    map: Mutex<Lru<String, Latest>>,
}

impl Default for LatestEvents {
    fn default() -> Self {
        LatestEvents {
            map: Mutex::new(Lru::new(KEPT)),
        }
    }
}

impl LatestEvents {
    /// The event of scenario `id` read when `counter` stood at `count`.
    pub fn get(&self, id: &str, counter: &watch::Receiver<u64>, count: u64) -> Option<Arc<Announced>> {
        let mut map = self.map.lock().expect("latest events");
        let latest = map.get(id)?;
        (latest.count == count && latest.counter.same_channel(counter))
            .then(|| latest.event.clone())
    }

    /// Keeps `event`, read of scenario `id` when `counter` stood at `count`.
    pub fn put(&self, id: &str, counter: &watch::Receiver<u64>, count: u64, event: Arc<Announced>) {
        let latest = Latest {
            counter: counter.clone(),
            count,
            event,
        };
        self.map
            .lock()
            .expect("latest events")
            .insert(id.to_owned(), latest);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_is_reused_at_its_count_on_its_counter_only() {
        let latest = LatestEvents::default();
        let (sender, counter) = watch::channel(0u64);
        let event = Arc::new(("scenario", Arc::from(r#"{"n": 1}"#), None));
        latest.put("s", &counter, 3, event.clone());
        assert_eq!(latest.get("s", &counter, 3), Some(event));
        assert_eq!(latest.get("s", &counter, 4), None, "a later change");
        let (_, another) = watch::channel(0u64);
        assert_eq!(latest.get("s", &another, 3), None, "a counter made anew");
        assert_eq!(latest.get("t", &counter, 3), None);
        drop(sender);
    }
}
