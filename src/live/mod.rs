//! What is kept in memory for the sessions in use, by concern: the locks
//! that serialize a session's answers ([`locks`]), the counters whoever
//! waits for a change watches ([`changes`]), the computations running here
//! ([`computations`]), the planners of sessions in use ([`planners`]) and
//! of scenario versions ([`versions`]), the rows their last answer
//! left ([`kept`]) and the latest events of followed scenarios
//! ([`latest`]). Each has its own lock; what
//! concerns several of them (a computation's end, a deletion) is here. All
//! of it can be rebuilt from the store.

pub mod changes;
pub mod computations;
pub mod kept;
pub mod latest;
pub mod locks;
pub mod planners;
pub mod versions;

use implicit_goals_core::Planner;

use changes::Changes;
use computations::Computations;
use kept::KeptRows;
pub use kept::KeptSession;
use locks::SessionLocks;
use planners::Planners;
pub use planners::{SessionPlanner, SharedPlanner};

/// In-memory state of the sessions in use; all of it can be rebuilt from
/// the store.
pub struct Live {
    /// Per-session answer locks.
    pub locks: SessionLocks,
    /// Change counters for whoever waits.
    pub changes: Changes,
    /// The computations running here.
    pub computations: Computations,
    /// The planners of sessions in use.
    planners: Planners,
    /// The rows of sessions awaiting an answer.
    pub kept: KeptRows,
    /// The latest event of each followed scenario.
    pub latest_events: latest::LatestEvents,
}

impl Live {
    /// Live state that caches at most `planner_capacity` planners.
    pub fn new(planner_capacity: usize) -> Self {
        Live {
            locks: SessionLocks::default(),
            changes: Changes::default(),
            computations: Computations::default(),
            planners: Planners::new(planner_capacity),
            kept: KeptRows::default(),
            latest_events: latest::LatestEvents::default(),
        }
    }

    /// A computation of `id` starts here (claimed: the stored status is
    /// `computing` now).
    pub fn computation_started(&self, id: &str) {
        self.computations.start(id);
        self.changes.changed(id);
    }

    /// Records progress of a running computation (a change when it moved).
    pub fn set_progress(&self, id: &str, progress: crate::views::status::Progress) {
        if self.computations.set_progress(id, progress) {
            self.changes.changed(id);
        }
    }

    /// A computation ended (the store has its results now): its planner
    /// (with the count of the session's warnings) is kept unless the
    /// session was deleted meanwhile; its followers follow it no more.
    pub fn computation_ended(&self, id: &str, planner: Option<(Planner, usize)>) {
        let deleted = self.computations.end(id);
        self.changes.changed(id);
        self.changes.unfollow(id);
        if deleted {
            self.changes.close(id);
        } else if let Some((planner, warnings)) = planner {
            self.keep_planner(id, planner, warnings);
        }
    }

    /// Keeps a planner for later answers, in step with a session that has
    /// `warnings` warnings; a session whose planner goes to make room
    /// loses its kept row, which cannot restore one.
    pub fn keep_planner(&self, id: &str, planner: Planner, warnings: usize) -> SessionPlanner {
        let (shared, dropped) = self.planners.keep(id, planner, warnings);
        for id in dropped {
            self.kept.forget(&id);
        }
        shared
    }

    /// The cached planner of a session whose stored row has `warnings`
    /// warnings, unless it is out of step with it.
    pub fn planner(&self, id: &str, warnings: usize) -> Option<SessionPlanner> {
        self.planners.get(id, warnings)
    }

    /// Records that a session's cached planner is in step with a stored
    /// session of `warnings` warnings (after an answer it took).
    pub fn planner_in_step(&self, id: &str, warnings: usize) {
        self.planners.in_step(id, warnings);
    }

    /// Forgets everything about a deleted session; a running computation
    /// sees [`Computations::is_deleted`] and stops, and its watchers are
    /// woken when it ends.
    pub fn forget(&self, id: &str) {
        self.kept.forget(id);
        self.planners.forget(id);
        self.locks.forget(id);
        if !self.computations.delete(id) {
            self.changes.close(id);
        }
    }

    /// What is held in memory: session locks, change counters, running
    /// computations and kept rows together, and the planners.
    pub fn len(&self) -> (usize, usize) {
        let held = self.locks.count()
            + self.changes.count()
            + self.computations.count()
            + self.kept.count();
        (held, self.planners.count())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::records::SessionRow;

    fn planner() -> Planner {
        crate::examples::example_planner("museum", Default::default())
    }

    #[test]
    fn planners_are_evicted_least_recently_used_first() {
        let live = Live::new(2);
        live.keep_planner("a", planner(), 0);
        live.keep_planner("b", planner(), 0);
        assert!(live.planner("a", 0).is_some(), "a is used again");
        live.keep_planner("c", planner(), 0);
        assert!(
            live.planner("b", 0).is_none(),
            "b was the least recently used"
        );
        assert!(live.planner("a", 0).is_some() && live.planner("c", 0).is_some());
        assert_eq!(live.len(), (0, 2));
    }

    #[test]
    fn a_deleted_session_leaves_nothing_behind() {
        let live = Live::new(4);
        live.keep_planner("idle", planner(), 0);
        let _lock = live.locks.of("idle");
        let watching = live.changes.watch("idle");
        live.forget("idle");
        assert!(watching.has_changed().is_err(), "its watchers see the end");
        live.computation_started("running");
        let running = live.changes.watch("running");
        live.set_progress(
            "running",
            crate::views::status::Progress {
                phase: implicit_goals_core::Phase::Strategy,
                done: 1,
                total: 2,
            },
        );
        live.forget("running");
        assert!(live.computations.is_deleted("running"));
        assert!(running.has_changed().is_ok(), "open until it stops");
        live.computation_ended("running", Some((planner(), 0)));
        assert!(running.has_changed().is_err());
        assert_eq!(live.len(), (0, 0));
        assert!(live.planner("running", 0).is_none() && !live.computations.is_deleted("running"));
    }

    /// A session kept as an answer keeps it.
    fn kept(id: &str) -> KeptSession {
        KeptSession {
            row: SessionRow::blank(id),
            answers: Vec::new(),
        }
    }

    #[test]
    fn a_dropped_planner_takes_its_row_with_it() {
        let live = Live::new(1);
        live.keep_planner("a", planner(), 0);
        live.kept.keep(kept("a"));
        live.kept.keep(kept("b"));
        live.keep_planner("b", planner(), 0);
        assert!(
            live.kept.get("a", 0).is_none(),
            "a's row cannot restore its planner"
        );
        assert!(
            live.kept.get("b", 0).is_some(),
            "b's planner was not dropped"
        );
        assert_eq!(live.len().0, 1);
    }
}
