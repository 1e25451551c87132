//! The rows of sessions awaiting an answer, as this process last wrote or
//! read each: the next answer starts from it without reading the row (its
//! commit checks that no other process answered since). Bounded by count
//! and by the bytes of the requests and analyses kept, least recently kept
//! dropped first.

use std::sync::Mutex;

use crate::lru::Lru;
use crate::store::records::{AnswerRow, SessionRow};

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

/// Sessions kept at most.
const KEPT_SESSIONS: usize = 8192;

/// Bytes of requests and analyses kept at most.
pub(super) const KEPT_BYTES: usize = 64 << 20;

/// A larger session is not kept: it would take the room of many.
pub(super) const LARGEST_KEPT_BYTES: usize = KEPT_BYTES / 64;

/// The kept rows, by session id.
pub struct KeptRows {
    rows: Mutex<Lru<String, KeptSession>>,
}

impl Default for KeptRows {
    fn default() -> Self {
        let weigh = |kept: &KeptSession| kept.bytes();
        KeptRows {
            rows: Mutex::new(Lru::weighed(KEPT_SESSIONS, KEPT_BYTES, weigh)),
        }
    }
}

impl KeptRows {
    fn rows(&self) -> std::sync::MutexGuard<'_, Lru<String, KeptSession>> {
        self.rows.lock().expect("kept rows")
    }

    /// Keeps a session as the store has it now, for its next answer; one
    /// larger than [`LARGEST_KEPT_BYTES`] is not kept (nor its older row).
    pub fn keep(&self, kept: KeptSession) {
        let mut rows = self.rows();
        if kept.bytes() > LARGEST_KEPT_BYTES {
            rows.remove(&kept.row.id);
            return;
        }
        rows.insert(kept.row.id.clone(), kept);
    }

    /// The session as kept, unless it has expired by `now` (milliseconds).
    pub fn get(&self, id: &str, now: i64) -> Option<KeptSession> {
        let rows = self.rows();
        let kept = rows.peek(id)?;
        (kept.row.expires_at.is_none_or(|at| at > now)).then(|| kept.clone())
    }

    /// Drops the kept row of a session that changed elsewhere or was
    /// deleted.
    pub fn forget(&self, id: &str) {
        self.rows().remove(id);
    }

    /// Drops the row of a session whose planner was dropped, unless it can
    /// restore one.
    pub fn forget_unrestorable(&self, id: &str) {
        let mut rows = self.rows();
        if rows.peek(id).is_some_and(|k| !k.restorable) {
            rows.remove(id);
        }
    }

    /// Drops the kept rows of a deleted scenario's sessions.
    pub fn forget_sessions_of(&self, scenario: &str) {
        (self.rows()).retain(|_, kept| kept.row.scenario_id.as_deref() != Some(scenario));
    }

    /// Rows kept, and the bytes they take.
    pub fn size(&self) -> (usize, usize) {
        let rows = self.rows();
        (rows.len(), rows.weight())
    }
}
