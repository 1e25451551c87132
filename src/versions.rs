//! The planners of scenario versions, kept in memory: one per scenario and
//! version of its prior, shared by every session of that version, so that
//! its strategy memo is computed once for all of them. Each comes with the
//! start a new session of that version takes. All of it can be rebuilt
//! from the store.

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex};

use crate::live::SharedPlanner;
use crate::participation::Participation;
use crate::views::results::ResultsView;
use crate::views::status::{Progress, Status};
use crate::views::step::StepView;

/// A scenario version's planner and the start of its sessions.
pub struct VersionPlanner {
    /// The planner, restored from the scenario's analysis, under the
    /// version's prior.
    pub planner: SharedPlanner,
    /// `awaiting_answer` or `finished`.
    pub status: Status,
    /// The results under the version.
    pub results: ResultsView,
    /// The first step under it.
    pub step: StepView,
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
}

/// The version planners, least recently used dropped first.
pub struct Versions {
    map: Mutex<VersionMap>,
    capacity: usize,
}

#[derive(Default)]
struct VersionMap {
    entries: HashMap<(String, i64), (Arc<VersionPlanner>, u64)>,
    clock: u64,
    /// Scenarios whose fit runs in this process.
    fitting: HashSet<String>,
    /// The heads of computed scenarios.
    heads: HashMap<String, Arc<ScenarioHead>>,
}

impl Versions {
    /// At most `capacity` planners.
    pub fn new(capacity: usize) -> Self {
        Versions {
            map: Mutex::default(),
            capacity: capacity.max(1),
        }
    }

    fn map(&self) -> std::sync::MutexGuard<'_, VersionMap> {
        self.map.lock().expect("the version planners")
    }

    /// The planner of a scenario's version, if kept.
    pub fn get(&self, scenario: &str, version: i64) -> Option<Arc<VersionPlanner>> {
        let mut map = self.map();
        map.clock += 1;
        let now = map.clock;
        let (planner, used) = map.entries.get_mut(&(scenario.to_owned(), version))?;
        *used = now;
        Some(planner.clone())
    }

    /// Keeps a version's planner, unless one is kept already (another
    /// request built it meanwhile): the one kept.
    pub fn keep(
        &self,
        scenario: &str,
        version: i64,
        planner: VersionPlanner,
    ) -> Arc<VersionPlanner> {
        let mut map = self.map();
        map.clock += 1;
        let now = map.clock;
        let key = (scenario.to_owned(), version);
        if let Some((kept, used)) = map.entries.get_mut(&key) {
            *used = now;
            return kept.clone();
        }
        while map.entries.len() >= self.capacity {
            let oldest = (map.entries.iter())
                .min_by_key(|(_, (_, used))| *used)
                .map(|(key, _)| key.clone());
            match oldest {
                Some(oldest) => map.entries.remove(&oldest),
                None => break,
            };
        }
        let planner = Arc::new(planner);
        map.entries.insert(key, (planner.clone(), now));
        planner
    }

    /// Drops every planner of a deleted scenario.
    pub fn forget(&self, scenario: &str) {
        let mut map = self.map();
        map.entries.retain(|(s, _), _| s != scenario);
        map.heads.remove(scenario);
    }

    /// The head of a computed scenario, if kept.
    pub fn head(&self, scenario: &str) -> Option<Arc<ScenarioHead>> {
        self.map().heads.get(scenario).cloned()
    }

    /// Keeps the head of a computed scenario (forgetting every head kept
    /// when there are many: they are read again from the store).
    pub fn keep_head(&self, scenario: &str, head: ScenarioHead) -> Arc<ScenarioHead> {
        let mut map = self.map();
        if map.heads.len() >= 16 * self.capacity {
            map.heads.clear();
        }
        let head = Arc::new(head);
        map.heads.insert(scenario.to_owned(), head.clone());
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
    fn a_full_cache_drops_the_least_recently_used_version() {
        let versions = Versions::new(2);
        assert!(versions.start_fit("s") && !versions.start_fit("s"));
        versions.end_fit("s");
        assert!(versions.start_fit("s"));
        assert!(versions.get("s", 0).is_none());
    }
}
