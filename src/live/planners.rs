//! The planners of sessions in use, least recently used dropped first, so
//! that an answer seldom restores one from the stored analysis. Each is
//! kept with the number of its session's warnings it is in step with:
//! another process's answer that moved the stored analysis to another
//! strategy tier adds a warning, and then the planner is stale.

use std::sync::{Arc, Mutex};

use crate::lru::Lru;
use crate::views::lexicon::Lexicon;
use implicit_goals_core::Planner;

/// A planner shared between requests of one session.
pub type SharedPlanner = Arc<Mutex<Planner>>;

/// A session's planner, and its words, which reads take without the
/// planner's lock.
#[derive(Clone)]
pub struct SessionPlanner {
    /// The planner.
    pub planner: SharedPlanner,
    /// Its session's words.
    pub words: Arc<Lexicon>,
}

impl SessionPlanner {
    /// `planner`, to share, with its words.
    pub fn new(planner: Planner) -> Self {
        SessionPlanner {
            words: Arc::new(Lexicon::of(&planner)),
            planner: Arc::new(Mutex::new(planner)),
        }
    }
}

/// At most a given number of planners.
pub struct Planners {
    kept: Mutex<Lru<String, (SessionPlanner, usize)>>,
}

impl Planners {
    /// At most `capacity` planners.
    pub fn new(capacity: usize) -> Self {
        Planners {
            kept: Mutex::new(Lru::new(capacity)),
        }
    }

    fn kept(&self) -> std::sync::MutexGuard<'_, Lru<String, (SessionPlanner, usize)>> {
        self.kept.lock().expect("planners")
    }

    /// Keeps a planner in step with a session of `warnings` warnings; the
    /// sessions whose planners were dropped to make room.
    pub fn keep(
        &self,
        id: &str,
        planner: Planner,
        warnings: usize,
    ) -> (SessionPlanner, Vec<String>) {
        let shared = SessionPlanner::new(planner);
        let dropped = self
            .kept()
            .insert(id.to_owned(), (shared.clone(), warnings));
        (shared, dropped.into_iter().map(|(id, _)| id).collect())
    }

    /// The planner of a session whose stored row has `warnings` warnings,
    /// unless it is out of step with it.
    pub fn get(&self, id: &str, warnings: usize) -> Option<SessionPlanner> {
        match self.kept().get(id) {
            Some((planner, seen)) if *seen == warnings => Some(planner.clone()),
            _ => None,
        }
    }

    /// Records that a session's planner is in step with a stored session of
    /// `warnings` warnings (after an answer it took).
    pub fn in_step(&self, id: &str, warnings: usize) {
        if let Some((_, seen)) = self.kept().get(id) {
            *seen = warnings;
        }
    }

    /// Drops a session's planner.
    pub fn forget(&self, id: &str) {
        self.kept().remove(id);
    }

    /// Planners kept.
    pub fn count(&self) -> usize {
        self.kept().len()
    }
}
