//! Change notification: whoever waits for a session to change (a held
//! request, an event stream) watches a counter that each change moves; a
//! session that follows its computing scenario changes when the scenario
//! does. Dropping a session's counter (its deletion) wakes its watchers
//! with the end of the channel.

use std::collections::HashMap;
use std::sync::Mutex;

use tokio::sync::watch;

/// Counters kept before the ones nobody watches are dropped.
const UNWATCHED_KEPT: usize = 1024;

/// The change counters of the sessions someone waits for.
pub struct Changes {
    map: Mutex<ChangeMap>,
}

struct ChangeMap {
    counters: HashMap<String, watch::Sender<u64>>,
    /// The sessions that follow a computing scenario, by its id.
    followers: HashMap<String, Vec<String>>,
    /// The size at which unwatched counters are dropped (see
    /// [`super::locks`]).
    sweep_at: usize,
}

impl Default for Changes {
    fn default() -> Self {
        Changes {
            map: Mutex::new(ChangeMap {
                counters: HashMap::new(),
                followers: HashMap::new(),
                sweep_at: UNWATCHED_KEPT,
            }),
        }
    }
}

impl Changes {
    fn map(&self) -> std::sync::MutexGuard<'_, ChangeMap> {
        self.map.lock().expect("change counters")
    }

    /// A receiver that sees the session's next change. Take it before
    /// reading the store, so that no change is missed.
    pub fn watch(&self, id: &str) -> watch::Receiver<u64> {
        let mut map = self.map();
        if let Some(counter) = map.counters.get(id) {
            return counter.subscribe();
        }
        if map.counters.len() >= map.sweep_at {
            map.counters.retain(|_, c| c.receiver_count() > 0);
            map.sweep_at = UNWATCHED_KEPT.max(2 * map.counters.len());
        }
        let (counter, receiver) = watch::channel(0);
        map.counters.insert(id.to_owned(), counter);
        receiver
    }

    /// Wakes whoever waits for a change of `id` or of a session following it.
    pub fn changed(&self, id: &str) {
        let map = self.map();
        let followers = map.followers.get(id).into_iter().flatten();
        for id in std::iter::once(id).chain(followers.map(String::as_str)) {
            if let Some(counter) = map.counters.get(id) {
                counter.send_modify(|n| *n += 1);
            }
        }
    }

    /// Wakes whoever waits for a change of any session.
    pub fn changed_all(&self) {
        for counter in self.map().counters.values() {
            counter.send_modify(|n| *n += 1);
        }
    }

    /// Makes a session that waits for its scenario's computation change
    /// whenever the scenario does, until [`Changes::unfollow`]. Call it
    /// before reading the scenario, so that no change is missed.
    pub fn follow(&self, session: &str, scenario: &str) {
        let mut map = self.map();
        let followers = map.followers.entry(scenario.to_owned()).or_default();
        if !followers.iter().any(|f| f == session) {
            followers.push(session.to_owned());
        }
    }

    /// The scenario's computation ended: its followers read the stored end
    /// now, and follow it no more.
    pub fn unfollow(&self, scenario: &str) {
        self.map().followers.remove(scenario);
    }

    /// A deleted session: its watchers see the channel end.
    pub fn close(&self, id: &str) {
        let mut map = self.map();
        map.counters.remove(id);
        map.followers.remove(id);
    }

    /// Counters kept.
    pub fn count(&self) -> usize {
        self.map().counters.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_follower_changes_with_its_scenario_and_a_close_ends_its_watch() {
        let changes = Changes::default();
        let mut session = changes.watch("session");
        changes.follow("session", "scenario");
        changes.changed("scenario");
        assert!(session.has_changed().unwrap());
        session.borrow_and_update();
        changes.unfollow("scenario");
        changes.changed("scenario");
        assert!(!session.has_changed().unwrap());
        changes.close("session");
        assert!(session.has_changed().is_err(), "closed");
    }

    #[test]
    fn counters_nobody_watches_do_not_accumulate() {
        let changes = Changes::default();
        let _kept = changes.watch("watched");
        for i in 0..20_000 {
            drop(changes.watch(&format!("session {i}")));
        }
        assert!(changes.count() <= UNWATCHED_KEPT + 1, "{}", changes.count());
    }
}
