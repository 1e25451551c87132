//! What is kept in memory for the sessions in use, in one bounded map:
//! per-session answer locks, the progress of running computations, change
//! notifications for waiters, a least-recently-used cache of planners, and
//! the row that each session's last answer or read in this process left,
//! for its next answer. All of it can be rebuilt from the store.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use tokio::sync::watch;

use crate::store::records::{AnswerRow, SessionRow};
use crate::views::status::Progress;
use implicit_goals_core::Planner;

/// A planner shared between requests of one session.
pub type SharedPlanner = Arc<Mutex<Planner>>;

/// Sessions kept in memory past their use, besides those with a cached
/// planner: beyond this many entries, idle ones are dropped.
const IDLE_SESSIONS: usize = 1024;

/// In-memory state of the sessions in use, in one bounded map; all of it
/// can be rebuilt from the store.
pub struct Live {
    sessions: Mutex<LiveMap>,
    planner_capacity: usize,
}

#[derive(Default)]
struct LiveMap {
    entries: HashMap<String, LiveSession>,
    /// Counts uses, for least-recently-used eviction of planners.
    clock: u64,
    /// Entries holding a planner.
    planners: usize,
    /// The sessions that follow a computing scenario (by its id): they
    /// change when it does.
    followers: HashMap<String, Vec<String>>,
    /// Sessions awaiting an answer, as this process last wrote or read
    /// each: the next answer starts from it without reading the row (its
    /// commit checks that no other process answered since).
    written: KeptRows,
}

/// A stored session and its answers, kept for its next answer.
#[derive(Debug, Clone)]
pub struct KeptSession {
    /// Its row.
    pub row: SessionRow,
    /// Its answers, in order.
    pub answers: Vec<AnswerRow>,
    /// Kept with its request and analysis, which restore its planner: it
    /// serves without a cached planner. Otherwise it was kept without what
    /// is kept elsewhere (a scenario version's results, a cached planner's
    /// analysis), and a session that is not a scenario's serves only while
    /// its planner is cached.
    pub restorable: bool,
}

impl KeptSession {
    /// What its request and analysis take, which only a restorable one
    /// holds; the rest of a row is small.
    fn bytes(&self) -> usize {
        self.row.request.len() + self.row.analysis.as_ref().map_or(0, String::len)
    }
}

/// Sessions whose rows [`LiveMap::written`] keeps at most; beyond, the
/// older half is dropped.
const WRITTEN_SESSIONS: usize = 8192;

/// Bytes of requests and analyses that [`LiveMap::written`] keeps at most;
/// beyond, the older half is dropped.
const WRITTEN_BYTES: usize = 64 << 20;

/// A larger session is not kept: it would take the room of many.
const LARGEST_KEPT_BYTES: usize = WRITTEN_BYTES / 64;

/// The kept rows, by session id, each with when it was kept
/// ([`LiveMap::clock`]), and the bytes they take together.
#[derive(Default)]
struct KeptRows {
    rows: HashMap<String, (Box<KeptSession>, u64)>,
    bytes: usize,
}

impl KeptRows {
    fn insert(&mut self, kept: KeptSession, at: u64) {
        let bytes = kept.bytes();
        if bytes > LARGEST_KEPT_BYTES {
            self.remove(&kept.row.id);
            return;
        }
        self.bytes += bytes;
        if let Some((old, _)) = self.rows.insert(kept.row.id.clone(), (Box::new(kept), at)) {
            self.bytes -= old.bytes();
        }
        if self.rows.len() > WRITTEN_SESSIONS || self.bytes > WRITTEN_BYTES {
            // Amortized O(1): the older half goes at once.
            let mut kept: Vec<u64> = self.rows.values().map(|(_, at)| *at).collect();
            let half = kept.len() / 2;
            let (_, median, _) = kept.select_nth_unstable(half);
            let median = *median;
            self.retain(|_, at| at >= median);
        }
    }

    fn get(&self, id: &str) -> Option<&KeptSession> {
        self.rows.get(id).map(|(kept, _)| &**kept)
    }

    fn remove(&mut self, id: &str) {
        if let Some((old, _)) = self.rows.remove(id) {
            self.bytes -= old.bytes();
        }
    }

    fn retain(&mut self, keep: impl Fn(&KeptSession, u64) -> bool) {
        let mut bytes = 0;
        self.rows.retain(|_, (kept, at)| {
            let keep = keep(kept, *at);
            if keep {
                bytes += kept.bytes();
            }
            keep
        });
        self.bytes = bytes;
    }
}

/// What is kept for one session.
struct LiveSession {
    /// Serializes answers (and deletion) of the session.
    lock: Arc<tokio::sync::Mutex<()>>,
    /// Progress of its running computation.
    progress: Option<Progress>,
    /// A worker is computing it.
    computing: bool,
    /// Deleted while computing: the computation stops and stores nothing.
    deleted: bool,
    /// Its planner, for later answers without a restore, with the number of
    /// the session's warnings it was in step with: another process's
    /// answer that moved the stored analysis to another strategy tier adds
    /// a warning, and then this planner is stale.
    planner: Option<(SharedPlanner, usize)>,
    /// When it was last used ([`LiveMap::clock`]).
    used: u64,
    /// Counts the changes of the stored session, for the requests and
    /// event streams that wait for one.
    changes: watch::Sender<u64>,
}

impl Default for LiveSession {
    fn default() -> Self {
        LiveSession {
            lock: Arc::default(),
            progress: None,
            computing: false,
            deleted: false,
            planner: None,
            used: 0,
            changes: watch::channel(0).0,
        }
    }
}

impl LiveSession {
    /// Nothing in it is needed: no request holds its lock or waits for a
    /// change, no computation runs, no planner is cached.
    fn is_idle(&self) -> bool {
        Arc::strong_count(&self.lock) == 1
            && self.changes.receiver_count() == 0
            && !self.computing
            && self.planner.is_none()
    }
}

impl LiveMap {
    /// The entry of `id`, created if missing (dropping idle entries first
    /// when the map is full), marked as used now.
    fn entry(&mut self, id: &str, planner_capacity: usize) -> &mut LiveSession {
        if !self.entries.contains_key(id) && self.entries.len() >= planner_capacity + IDLE_SESSIONS
        {
            // Amortized O(1): afterwards only entries in use and cached
            // planners are left.
            self.entries.retain(|_, session| !session.is_idle());
        }
        self.clock += 1;
        let used = self.clock;
        let session = self.entries.entry(id.to_owned()).or_default();
        session.used = used;
        session
    }

    /// Wakes whoever waits for a change of `id` or of a session following it.
    fn announce(&self, id: &str) {
        let followers = self.followers.get(id).into_iter().flatten();
        for id in std::iter::once(id).chain(followers.map(String::as_str)) {
            if let Some(session) = self.entries.get(id) {
                session.changes.send_modify(|n| *n += 1);
            }
        }
    }

    /// Drops `id`'s entry if nothing in it is needed.
    fn release(&mut self, id: &str) {
        if self.entries.get(id).is_some_and(LiveSession::is_idle) {
            self.entries.remove(id);
        }
    }

    /// Drops the least recently used planner.
    fn evict_planner(&mut self) {
        let victim = (self.entries.iter())
            .filter(|(_, session)| session.planner.is_some())
            .min_by_key(|(_, session)| session.used)
            .map(|(id, _)| id.clone());
        if let Some(victim) = victim {
            if let Some(session) = self.entries.get_mut(&victim) {
                session.planner = None;
            }
            // Its kept row is of no use without the planner, unless it can
            // restore one.
            if self.written.get(&victim).is_some_and(|k| !k.restorable) {
                self.written.remove(&victim);
            }
            self.planners -= 1;
            self.release(&victim);
        }
    }
}

impl Live {
    /// Live state that caches at most `planner_capacity` planners.
    pub fn new(planner_capacity: usize) -> Self {
        Live {
            sessions: Mutex::default(),
            planner_capacity: planner_capacity.max(1),
        }
    }

    fn map(&self) -> std::sync::MutexGuard<'_, LiveMap> {
        self.sessions.lock().expect("live sessions")
    }

    /// The lock that serializes answers to one session.
    pub fn session_lock(&self, id: &str) -> Arc<tokio::sync::Mutex<()>> {
        self.map().entry(id, self.planner_capacity).lock.clone()
    }

    /// Marks a computation as running.
    pub fn computation_started(&self, id: &str) {
        let mut map = self.map();
        let session = map.entry(id, self.planner_capacity);
        session.computing = true;
        session.deleted = false;
        // Claimed: the stored status is `computing` now.
        map.announce(id);
    }

    /// Records progress of a running computation (a change when it moved).
    pub fn set_progress(&self, id: &str, progress: Progress) {
        let mut map = self.map();
        if let Some(session) = map.entries.get_mut(id) {
            if session.progress.replace(progress) != Some(progress) {
                map.announce(id);
            }
        }
    }

    /// Makes a session that waits for its scenario's computation change
    /// whenever the scenario does, until the computation ends. Call it
    /// before reading the scenario, so that no change is missed.
    pub fn follow(&self, session: &str, scenario: &str) {
        let mut map = self.map();
        let followers = map.followers.entry(scenario.to_owned()).or_default();
        if !followers.iter().any(|f| f == session) {
            followers.push(session.to_owned());
        }
    }

    /// A receiver that sees the session's next change (its computation
    /// ending, an answer, progress, deletion: the sender is dropped then).
    /// Take it before reading the store, so that no change is missed.
    pub fn watch(&self, id: &str) -> watch::Receiver<u64> {
        self.map()
            .entry(id, self.planner_capacity)
            .changes
            .subscribe()
    }

    /// Wakes whoever waits for a change of the session.
    pub fn changed(&self, id: &str) {
        self.map().announce(id);
    }

    /// Wakes whoever waits for a change of any session.
    pub fn changed_all(&self) {
        for session in self.map().entries.values() {
            session.changes.send_modify(|n| *n += 1);
        }
    }

    /// Progress of a running computation.
    pub fn progress(&self, id: &str) -> Option<Progress> {
        self.map().entries.get(id).and_then(|s| s.progress)
    }

    /// Marks a computation as ended (the store has its results now),
    /// keeping its planner (with the count of the session's warnings)
    /// unless the session was deleted meanwhile.
    pub fn computation_ended(&self, id: &str, planner: Option<(Planner, usize)>) {
        let mut map = self.map();
        let Some(session) = map.entries.get_mut(id) else {
            return;
        };
        let deleted = session.deleted;
        session.computing = false;
        session.deleted = false;
        session.progress = None;
        map.announce(id);
        // Its followers read the stored end now: they follow no more.
        map.followers.remove(id);
        if deleted {
            map.entries.remove(id);
        } else if let Some((planner, warnings)) = planner {
            self.cache_planner(&mut map, id, planner, warnings);
        } else {
            map.release(id);
        }
    }

    /// Keeps a planner for later answers, in step with a session that has
    /// `warnings` warnings, evicting the least recently used one when full.
    pub fn keep_planner(&self, id: &str, planner: Planner, warnings: usize) -> SharedPlanner {
        self.cache_planner(&mut self.map(), id, planner, warnings)
    }

    fn cache_planner(
        &self,
        map: &mut LiveMap,
        id: &str,
        planner: Planner,
        warnings: usize,
    ) -> SharedPlanner {
        let shared = Arc::new(Mutex::new(planner));
        let session = map.entry(id, self.planner_capacity);
        if session
            .planner
            .replace((shared.clone(), warnings))
            .is_none()
        {
            map.planners += 1;
        }
        while map.planners > self.planner_capacity {
            map.evict_planner();
        }
        shared
    }

    /// The cached planner of a session whose stored row has `warnings`
    /// warnings, unless it is out of step with it.
    pub fn planner(&self, id: &str, warnings: usize) -> Option<SharedPlanner> {
        let mut map = self.map();
        map.clock += 1;
        let now = map.clock;
        let session = map.entries.get_mut(id)?;
        session.used = now;
        match &session.planner {
            Some((planner, seen)) if *seen == warnings => Some(planner.clone()),
            _ => None,
        }
    }

    /// Records that a session's cached planner is in step with a stored
    /// session of `warnings` warnings (after an answer it took).
    pub fn planner_in_step(&self, id: &str, warnings: usize) {
        if let Some((_, seen)) = self
            .map()
            .entries
            .get_mut(id)
            .and_then(|s| s.planner.as_mut())
        {
            *seen = warnings;
        }
    }

    /// Keeps a session as the store has it now, for its next answer.
    pub fn keep_written(&self, kept: KeptSession) {
        let mut map = self.map();
        map.clock += 1;
        let now = map.clock;
        map.written.insert(kept, now);
    }

    /// The session as [`Live::keep_written`] kept it, unless it has expired.
    pub fn written(&self, id: &str, now: i64) -> Option<KeptSession> {
        let map = self.map();
        let kept = map.written.get(id)?;
        (kept.row.expires_at.is_none_or(|at| at > now)).then(|| kept.clone())
    }

    /// Drops the kept row of a session that changed elsewhere.
    pub fn forget_written(&self, id: &str) {
        self.map().written.remove(id);
    }

    /// Drops the kept rows of a deleted scenario's sessions (deleted with it).
    pub fn forget_sessions_of(&self, scenario: &str) {
        (self.map().written).retain(|kept, _| kept.row.scenario_id.as_deref() != Some(scenario));
    }

    /// Forgets everything about a deleted session; a running computation
    /// sees [`Live::is_deleted`] and stops.
    pub fn forget(&self, id: &str) {
        let mut map = self.map();
        map.written.remove(id);
        let Some(session) = map.entries.get_mut(id) else {
            return;
        };
        let had_planner = session.planner.take().is_some();
        session.progress = None;
        if session.computing {
            session.deleted = true;
        } else {
            map.entries.remove(id);
        }
        if had_planner {
            map.planners -= 1;
        }
    }

    /// Whether a session was deleted while computing.
    pub fn is_deleted(&self, id: &str) -> bool {
        self.map().entries.get(id).is_some_and(|s| s.deleted)
    }

    /// Sessions held in memory, and how many of them cache a planner.
    pub fn len(&self) -> (usize, usize) {
        let map = self.map();
        (map.entries.len(), map.planners)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::request::parse_session_request;
    use implicit_goals_core::Budget;

    fn planner() -> Planner {
        let body = format!(
            r#"{{"robot": {}, "humans": {}}}"#,
            include_str!("../examples/museum/robot.json"),
            include_str!("../examples/museum/humans.json")
        );
        let limits = implicit_goals_core::SizeLimits::default();
        let (_, task) = parse_session_request(body.as_bytes(), &limits).unwrap();
        Planner::analyze(task, Budget::default(), &mut |_, _, _| Ok(())).unwrap()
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
        assert_eq!(live.len(), (2, 2));
    }

    #[test]
    fn sessions_that_are_no_longer_used_do_not_accumulate() {
        let live = Live::new(4);
        let held = live.session_lock("held");
        let guard = held.clone().try_lock_owned().unwrap();
        for i in 0..20_000 {
            drop(live.session_lock(&format!("session {i}")));
        }
        let (sessions, _) = live.len();
        assert!(
            sessions <= 4 + IDLE_SESSIONS,
            "{sessions} sessions in memory"
        );
        // The held lock survived every sweep: the same mutex is handed out.
        assert!(Arc::ptr_eq(&held, &live.session_lock("held")));
        drop(guard);
    }

    #[test]
    fn a_deleted_session_leaves_nothing_behind() {
        let live = Live::new(4);
        live.keep_planner("idle", planner(), 0);
        live.forget("idle");
        live.computation_started("running");
        live.set_progress(
            "running",
            Progress {
                phase: implicit_goals_core::Phase::Strategy,
                done: 1,
                total: 2,
            },
        );
        live.forget("running");
        assert!(live.is_deleted("running"));
        live.computation_ended("running", Some((planner(), 0)));
        assert_eq!(live.len(), (0, 0));
        assert!(live.planner("running", 0).is_none() && !live.is_deleted("running"));
    }

    /// A session kept whole, with `bytes` of request.
    fn whole(id: &str, bytes: usize) -> KeptSession {
        KeptSession {
            row: SessionRow {
                id: id.to_owned(),
                created_at: String::new(),
                status: crate::views::status::Status::AwaitingAnswer,
                request: "x".repeat(bytes),
                options: sqlx::types::Json(serde_json::Value::Null),
                warnings: sqlx::types::Json(Vec::new()),
                progress: None,
                analysis: None,
                results: None,
                step: None,
                failure: None,
                expires_at: None,
                kind: String::new(),
                scenario_id: None,
                prior_version: None,
                name: None,
                participant: None,
                abandons_at: None,
                abandon_after: None,
                closed_at: None,
            },
            answers: Vec::new(),
            restorable: true,
        }
    }

    #[test]
    fn whole_rows_past_their_room_drop_the_oldest_half() {
        let live = Live::new(4);
        let size = LARGEST_KEPT_BYTES;
        let fit = WRITTEN_BYTES / size;
        for i in 0..=fit {
            live.keep_written(whole(&format!("s{i}"), size));
        }
        let kept: Vec<usize> = (0..=fit)
            .filter(|i| live.written(&format!("s{i}"), 0).is_some())
            .collect();
        let rows = fit + 1;
        assert_eq!(
            kept,
            (rows / 2..rows).collect::<Vec<_>>(),
            "the older half went"
        );
        let map = live.map();
        assert_eq!(map.written.bytes, kept.len() * size);
    }

    #[test]
    fn a_session_too_large_to_keep_is_not_kept_and_drops_its_older_row() {
        let live = Live::new(4);
        live.keep_written(whole("large", 10));
        live.keep_written(whole("large", LARGEST_KEPT_BYTES + 1));
        assert!(live.written("large", 0).is_none());
        assert_eq!(live.map().written.bytes, 0);
        live.keep_written(whole("large", 10));
        live.keep_written(whole("large", 20));
        live.forget_written("other");
        assert_eq!(live.written("large", 0).unwrap().row.request.len(), 20);
        assert_eq!(live.map().written.bytes, 20);
    }
}
