//! The latest event of each scenario someone follows, shared by its
//! followers: they all wake on the same tick, and one of them reads the
//! scenario for all (the others wait for that read rather than reading it
//! too). An event is reused only by a follower of the same change counter
//! at the same count, so a follower never gets an event older than the
//! change that woke it.

use std::future::Future;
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

/// One scenario's latest event, behind the lock its reader holds.
type Slot = Arc<tokio::sync::Mutex<Option<Latest>>>;

/// The latest events, by scenario id.
pub struct LatestEvents {
    map: Mutex<Lru<String, Slot>>,
}

impl Default for LatestEvents {
    fn default() -> Self {
        LatestEvents {
            map: Mutex::new(Lru::new(KEPT)),
        }
    }
}

impl LatestEvents {
    /// The event of scenario `id` as of `counter` at `count`: the one kept,
    /// or `read`'s, which then is kept. Followers that ask at once wait
    /// for one read.
    pub async fn get_or_read<E, F>(
        &self,
        id: &str,
        counter: &watch::Receiver<u64>,
        count: u64,
        read: F,
    ) -> Result<Arc<Announced>, E>
    where
        F: Future<Output = Result<Arc<Announced>, E>>,
    {
        let slot = {
            let mut map = self.map.lock().expect("latest events");
            match map.get(id) {
                Some(slot) => slot.clone(),
                None => {
                    let slot = Slot::default();
                    map.insert(id.to_owned(), slot.clone());
                    slot
                }
            }
        };
        let mut latest = slot.lock().await;
        if let Some(kept) = latest.as_ref() {
            if kept.count == count && kept.counter.same_channel(counter) {
                return Ok(kept.event.clone());
            }
        }
        let event = read.await?;
        *latest = Some(Latest {
            counter: counter.clone(),
            count,
            event: event.clone(),
        });
        Ok(event)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn event(n: usize) -> Arc<Announced> {
        Arc::new(("scenario", Arc::from(format!("{{\"n\": {n}}}")), None))
    }

    #[tokio::test]
    async fn an_event_is_read_once_per_count_on_its_counter() {
        let latest = LatestEvents::default();
        let reads = AtomicUsize::new(0);
        let read = || async {
            let n = reads.fetch_add(1, Ordering::SeqCst);
            Ok::<_, ()>(event(n))
        };
        let (_sender, counter) = watch::channel(0u64);
        let (a, b) = tokio::join!(
            latest.get_or_read("s", &counter, 3, read()),
            latest.get_or_read("s", &counter, 3, read()),
        );
        assert_eq!((a.unwrap(), b.unwrap()), (event(0), event(0)));
        assert_eq!(
            reads.load(Ordering::SeqCst),
            1,
            "followers at once share a read"
        );
        let later = latest.get_or_read("s", &counter, 4, read()).await;
        assert_eq!(later.unwrap(), event(1), "a later change is read anew");
        let (_other, anew) = watch::channel(0u64);
        let made_anew = latest.get_or_read("s", &anew, 4, read()).await;
        assert_eq!(made_anew.unwrap(), event(2), "so is a counter made anew");
    }
}
