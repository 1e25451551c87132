//! The tasks that run beside every face: the worker, the sweeper of
//! expired sessions and the relay of other processes' changes.

use tracing::info;

use super::{changes, expiry, worker};
use crate::state::AppState;

/// The tasks that run beside every face: the worker that computes queued
/// sessions, the sweeper of expired ones, and the relay of other processes'
/// changes.
pub struct Background {
    state: AppState,
    worker: tokio::task::JoinHandle<()>,
    sweeper: tokio::task::JoinHandle<()>,
    relay: tokio::task::JoinHandle<()>,
}

impl Background {
    /// Starts them over `state`.
    pub fn start(state: &AppState) -> Self {
        Background {
            state: state.clone(),
            worker: tokio::spawn(worker::run(state.clone())),
            sweeper: tokio::spawn(expiry::run(state.clone())),
            relay: tokio::spawn(changes::run(state.clone())),
        }
    }

    /// Stops them, lets the worker store its state, and closes the store.
    pub async fn stop(self) {
        self.state.shutdown.cancel();
        let _ = self.worker.await;
        let _ = self.sweeper.await;
        let _ = self.relay.await;
        self.state.store.close().await;
        info!("stopped");
    }
}
