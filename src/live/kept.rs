//! The rows of sessions awaiting an answer, as this process last wrote
//! each: the next answer starts from it without reading the row (its
//! commit checks that no other process answered since). Kept without what
//! is kept elsewhere (a scenario version's results, a cached planner's
//! request and analysis), so that each is small; bounded by count, least
//! recently kept dropped first.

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
}

/// Sessions kept at most.
const KEPT_SESSIONS: usize = 8192;

/// The kept rows, by session id.
pub struct KeptRows {
    rows: Mutex<Lru<String, KeptSession>>,
}

impl Default for KeptRows {
    fn default() -> Self {
        KeptRows {
            rows: Mutex::new(Lru::new(KEPT_SESSIONS)),
        }
    }
}

impl KeptRows {
    fn rows(&self) -> std::sync::MutexGuard<'_, Lru<String, KeptSession>> {
        self.rows.lock().expect("kept rows")
    }

    /// Keeps a session as the store has it now, for its next answer.
    pub fn keep(&self, kept: KeptSession) {
        self.rows().insert(kept.row.id.clone(), kept);
    }

    /// The session as kept, unless it has expired by `now` (milliseconds).
    pub fn get(&self, id: &str, now: i64) -> Option<KeptSession> {
        let rows = self.rows();
        let kept = rows.peek(id)?;
        (kept.row.expires_at.is_none_or(|at| at > now)).then(|| kept.clone())
    }

    /// Drops the kept row of a session that changed elsewhere, was
    /// deleted, or whose planner was dropped.
    pub fn forget(&self, id: &str) {
        self.rows().remove(id);
    }

    /// Drops the kept rows of a deleted scenario's sessions.
    pub fn forget_sessions_of(&self, scenario: &str) {
        (self.rows()).retain(|_, kept| kept.row.scenario_id.as_deref() != Some(scenario));
    }

    /// How many rows are kept.
    pub fn count(&self) -> usize {
        self.rows().len()
    }
}
