//! The keys this process has looked up lately, by digest, so that a
//! participant's every request does not read the store to learn what its
//! key opens. A session key opens its session for as long as the session
//! exists (a deleted one is a `404` wherever the key is shown), so it is
//! kept as it is. A join key stops opening its scenario when the key is
//! replaced: this process forgets it then, and any process forgets a
//! scenario's join keys when another process announces a change of that
//! scenario (PostgreSQL's change feed), or when the feed was interrupted.

use std::collections::HashMap;
use std::sync::Mutex;

/// Keys kept at once; past it they are all read from the store again.
const KEPT: usize = 100_000;

/// What a cached key opens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Opens {
    /// A scenario's join view and joining it.
    Join(String),
    /// One session.
    Session(String),
}

#[derive(Default)]
struct Kept {
    by_digest: HashMap<String, Opens>,
    /// The digests of the join keys kept, by scenario.
    joins: HashMap<String, Vec<String>>,
}

/// The keys looked up lately.
#[derive(Default)]
pub struct KeyCache {
    kept: Mutex<Kept>,
}

impl KeyCache {
    fn kept(&self) -> std::sync::MutexGuard<'_, Kept> {
        self.kept.lock().expect("the key cache's lock")
    }

    /// What the key with `digest` opens, if it was looked up lately.
    pub fn get(&self, digest: &str) -> Option<Opens> {
        self.kept().by_digest.get(digest).cloned()
    }

    /// Keeps what the key with `digest` opens, as the store said.
    pub fn keep(&self, digest: &str, opens: Opens) {
        let mut kept = self.kept();
        if kept.by_digest.len() >= KEPT {
            *kept = Kept::default();
        }
        if let Opens::Join(scenario) = &opens {
            kept.joins
                .entry(scenario.clone())
                .or_default()
                .push(digest.to_owned());
        }
        kept.by_digest.insert(digest.to_owned(), opens);
    }

    /// Forgets the join keys of `scenario` (replaced, or the scenario
    /// changed in another process).
    pub fn forget_joins(&self, scenario: &str) {
        let mut kept = self.kept();
        if let Some(digests) = kept.joins.remove(scenario) {
            for digest in digests {
                kept.by_digest.remove(&digest);
            }
        }
    }

    /// Forgets every join key (what other processes did is unknown).
    pub fn forget_all_joins(&self) {
        let mut kept = self.kept();
        let joins = std::mem::take(&mut kept.joins);
        for digest in joins.into_values().flatten() {
            kept.by_digest.remove(&digest);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaced_join_keys_are_forgotten_and_session_keys_kept() {
        let cache = KeyCache::default();
        cache.keep("j1", Opens::Join("s".into()));
        cache.keep("k1", Opens::Session("a".into()));
        cache.keep("j2", Opens::Join("t".into()));
        cache.forget_joins("s");
        assert_eq!(cache.get("j1"), None);
        assert_eq!(cache.get("k1"), Some(Opens::Session("a".into())));
        assert_eq!(cache.get("j2"), Some(Opens::Join("t".into())));
        cache.forget_all_joins();
        assert_eq!(cache.get("j2"), None);
        assert_eq!(cache.get("k1"), Some(Opens::Session("a".into())));
    }
}
