//! The locks that serialize the answers (and the deletion) of one session
//! in this process. A lock no request holds is dropped once many are kept.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The lock of one session.
pub type SessionLock = Arc<tokio::sync::Mutex<()>>;

/// Locks kept before the ones no request holds are dropped.
const UNHELD_KEPT: usize = 1024;

/// One lock per session in use.
pub struct SessionLocks {
    locks: Mutex<Locks>,
}

struct Locks {
    by_session: HashMap<String, SessionLock>,
    /// The size at which unheld locks are dropped: twice what was held at
    /// the last sweep, so that sweeps stay amortized O(1).
    sweep_at: usize,
}

impl Default for SessionLocks {
    fn default() -> Self {
        SessionLocks {
            locks: Mutex::new(Locks {
                by_session: HashMap::new(),
                sweep_at: UNHELD_KEPT,
            }),
        }
    }
}

impl SessionLocks {
    /// The lock of session `id`: the same one for every request while any
    /// holds it.
    pub fn of(&self, id: &str) -> SessionLock {
        let mut locks = self.locks.lock().expect("session locks");
        if let Some(lock) = locks.by_session.get(id) {
            return lock.clone();
        }
        if locks.by_session.len() >= locks.sweep_at {
            locks
                .by_session
                .retain(|_, lock| Arc::strong_count(lock) > 1);
            locks.sweep_at = UNHELD_KEPT.max(2 * locks.by_session.len());
        }
        let lock = SessionLock::default();
        locks.by_session.insert(id.to_owned(), lock.clone());
        lock
    }

    /// Drops the lock of a deleted session (a request holding it keeps it).
    pub fn forget(&self, id: &str) {
        self.locks
            .lock()
            .expect("session locks")
            .by_session
            .remove(id);
    }

    /// Locks kept.
    pub fn count(&self) -> usize {
        self.locks.lock().expect("session locks").by_session.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locks_no_one_holds_do_not_accumulate() {
        let locks = SessionLocks::default();
        let held = locks.of("held");
        let guard = held.clone().try_lock_owned().unwrap();
        for i in 0..20_000 {
            drop(locks.of(&format!("session {i}")));
        }
        assert!(locks.count() <= UNHELD_KEPT + 1, "{} locks", locks.count());
        // The held lock survived every sweep: the same mutex is handed out.
        assert!(Arc::ptr_eq(&held, &locks.of("held")));
        drop(guard);
    }
}
