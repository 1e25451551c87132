//! The planners of scenario versions, kept in memory: one per scenario,
//! condition and version of its prior, shared by every session of that
//! version, so that
//! its strategy memo is computed once for all of them. Each comes with the
//! start a new session of that version takes. All of it can be rebuilt
//! from the store.

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex};

use tokio::sync::watch;

use crate::conditions::Conditions;
use crate::live::SessionPlanner;
use crate::lru::Lru;
use crate::participation::Participation;
use crate::store::records::Assignment;
use crate::store::steps::StoredStep;
use crate::views::status::{Progress, Status};
use crate::views::step::StepView;

/// A scenario version's planner and the start of its sessions.
pub struct VersionPlanner {
    /// The planner, restored from the scenario's analysis, under the
    /// version's prior, with its words (the results under the version).
    pub planner: SessionPlanner,
    /// `awaiting_answer` or `finished`.
    pub status: Status,
    /// The first step under it, as its sessions store it.
    pub step: StoredStep,
    /// The first step in words.
    pub step_view: StepView,
    /// The options echo of its condition.
    pub options: serde_json::Value,
    /// The scenario computation's last progress.
    pub progress: Option<Progress>,
}

/// What starting a session needs of a computed scenario, which never
/// changes once it is computed.
pub struct ScenarioHead {
    /// Its options echo.
    pub options: serde_json::Value,
    /// Its warnings.
    pub warnings: Vec<String>,
    /// Whether it learns its prior.
    pub learn: bool,
    /// How people take part in it.
    pub participation: Participation,
    /// Its conditions.
    pub conditions: Conditions,
    /// Their names, in its order.
    pub names: Vec<String>,
    /// How its joins are assigned to them (none with one condition).
    pub assignment: Option<Assignment>,
}

/// The version planners, least recently used dropped first.
pub struct Versions {
    map: Mutex<VersionMap>,
}

struct VersionMap {
    planners: Lru<VersionKey, Arc<VersionPlanner>>,
    /// The planners being built, each announcing its end.
    building: HashMap<VersionKey, watch::Receiver<bool>>,
    /// Scenarios whose fit runs in this process.
    fitting: HashSet<String>,
    /// The heads of computed scenarios.
    heads: Lru<String, Arc<ScenarioHead>>,
}

/// A scenario, one of its conditions, and a version of its prior.
type VersionKey = (String, String, i64);

/// What a request finds of a version's planner.
pub enum Finding {
    /// It is kept.
    Kept(Arc<VersionPlanner>),
    /// Another request builds it: this says when it is done.
    Building(watch::Receiver<bool>),
    /// Nobody builds it: the caller does, and ends with [`Versions::built`].
    Build(BuildTicket),
}

/// The one build under way of a version's planner.
pub struct BuildTicket {
    key: VersionKey,
    sender: watch::Sender<bool>,
}

/// Heads kept per planner kept: a head is small, and a scenario's
/// sessions need it whichever version they ask under.
const HEADS_PER_PLANNER: usize = 16;

impl Versions {
    /// At most `capacity` planners.
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Versions {
            map: Mutex::new(VersionMap {
                planners: Lru::new(capacity),
                building: HashMap::new(),
                fitting: HashSet::new(),
                heads: Lru::new(HEADS_PER_PLANNER * capacity),
            }),
        }
    }

    fn map(&self) -> std::sync::MutexGuard<'_, VersionMap> {
        self.map.lock().expect("the version planners")
    }

    /// Keeps a version's planner, unless one is kept already (another
    /// request built it meanwhile): the one kept.
    pub fn keep(
        &self,
        scenario: &str,
        condition: &str,
        version: i64,
        planner: VersionPlanner,
    ) -> Arc<VersionPlanner> {
        let mut map = self.map();
        let key = (scenario.to_owned(), condition.to_owned(), version);
        if let Some(kept) = map.planners.get(&key) {
            return kept.clone();
        }
        let planner = Arc::new(planner);
        map.planners.insert(key, planner.clone());
        planner
    }

    /// The planner of a version of a scenario's condition if kept; else
    /// the build under way to wait for; else the ticket to build it (one
    /// build at a time per version, so that requests that retry while a
    /// long build runs do not start more).
    pub fn find(&self, scenario: &str, condition: &str, version: i64) -> Finding {
        let mut map = self.map();
        let key = (scenario.to_owned(), condition.to_owned(), version);
        if let Some(kept) = map.planners.get(&key) {
            return Finding::Kept(kept.clone());
        }
        if let Some(building) = map.building.get(&key) {
            // A build whose ticket was dropped unfinished (it panicked)
            // is built again.
            if building.has_changed().is_ok() {
                return Finding::Building(building.clone());
            }
        }
        let (sender, receiver) = watch::channel(false);
        map.building.insert(key.clone(), receiver);
        Finding::Build(BuildTicket { key, sender })
    }

    /// Ends the build of `ticket`: keeps its planner (unless one is kept
    /// already), and wakes those waiting for it.
    pub fn built(
        &self,
        ticket: BuildTicket,
        planner: Option<VersionPlanner>,
    ) -> Option<Arc<VersionPlanner>> {
        let BuildTicket { key, sender } = ticket;
        let kept = planner.map(|planner| {
            let (scenario, condition, version) = &key;
            self.keep(scenario, condition, *version, planner)
        });
        self.map().building.remove(&key);
        sender.send_replace(true);
        kept
    }

    /// Drops every planner of a deleted scenario.
    pub fn forget(&self, scenario: &str) {
        let mut map = self.map();
        map.planners.retain(|(s, _, _), _| s != scenario);
        map.heads.remove(scenario);
    }

    /// The head of a computed scenario, if kept.
    pub fn head(&self, scenario: &str) -> Option<Arc<ScenarioHead>> {
        self.map().heads.get(scenario).cloned()
    }

    /// Keeps the head of a computed scenario.
    pub fn keep_head(&self, scenario: &str, head: ScenarioHead) -> Arc<ScenarioHead> {
        let head = Arc::new(head);
        self.map().heads.insert(scenario.to_owned(), head.clone());
        head
    }

    /// Marks a scenario's fit as running here; false if it runs already.
    pub fn start_fit(&self, scenario: &str) -> bool {
        self.map().fitting.insert(scenario.to_owned())
    }

    /// Marks a scenario's fit as ended.
    pub fn end_fit(&self, scenario: &str) {
        self.map().fitting.remove(scenario);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_fits_once_at_a_time() {
        let versions = Versions::new(2);
        assert!(versions.start_fit("s") && !versions.start_fit("s"));
        versions.end_fit("s");
        assert!(versions.start_fit("s"));
        assert!(matches!(
            versions.find("s", "default", 0),
            Finding::Build(_)
        ));
    }

    #[test]
    fn a_version_is_built_once_at_a_time() {
        let versions = Versions::new(2);
        let Finding::Build(ticket) = versions.find("s", "a", 1) else {
            panic!("nothing is built yet");
        };
        let Finding::Building(mut done) = versions.find("s", "a", 1) else {
            panic!("a second request builds it again");
        };
        assert!(matches!(versions.find("s", "b", 1), Finding::Build(_)));
        assert!(!*done.borrow_and_update());
        // A failed build keeps nothing, wakes its waiters, and the next
        // request builds it again.
        assert!(versions.built(ticket, None).is_none());
        assert!(*done.borrow());
        let Finding::Build(dropped) = versions.find("s", "a", 1) else {
            panic!("a failed build is not built again");
        };
        // A build that ended without a word (it panicked) is built again.
        drop(dropped);
        assert!(matches!(versions.find("s", "a", 1), Finding::Build(_)));
    }
}
