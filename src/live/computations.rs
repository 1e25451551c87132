//! The computations running in this process: their progress, and whether
//! their session was deleted meanwhile (the computation then stops and
//! stores nothing).

use std::collections::HashMap;
use std::sync::Mutex;

use crate::views::status::Progress;

/// The computations running here, by session (or scenario) id.
#[derive(Default)]
pub struct Computations {
    running: Mutex<HashMap<String, Running>>,
}

#[derive(Default)]
struct Running {
    progress: Option<Progress>,
    deleted: bool,
}

impl Computations {
    fn running(&self) -> std::sync::MutexGuard<'_, HashMap<String, Running>> {
        self.running.lock().expect("computations")
    }

    /// A computation of `id` starts here.
    pub fn start(&self, id: &str) {
        self.running().insert(id.to_owned(), Running::default());
    }

    /// Records its progress; whether it moved.
    pub fn set_progress(&self, id: &str, progress: Progress) -> bool {
        (self.running().get_mut(id)).is_some_and(|r| r.progress.replace(progress) != Some(progress))
    }

    /// Its progress, while it runs here.
    pub fn progress(&self, id: &str) -> Option<Progress> {
        self.running().get(id).and_then(|r| r.progress)
    }

    /// Its session was deleted: the computation stops at its next step;
    /// whether one was running.
    pub fn delete(&self, id: &str) -> bool {
        (self.running().get_mut(id))
            .map(|r| r.deleted = true)
            .is_some()
    }

    /// Whether its session was deleted while it ran.
    pub fn is_deleted(&self, id: &str) -> bool {
        self.running().get(id).is_some_and(|r| r.deleted)
    }

    /// It ended; whether its session was deleted meanwhile.
    pub fn end(&self, id: &str) -> bool {
        self.running().remove(id).is_some_and(|r| r.deleted)
    }

    /// Computations running here.
    pub fn count(&self) -> usize {
        self.running().len()
    }
}
