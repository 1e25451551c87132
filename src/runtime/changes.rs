//! Other processes' changes, woken here: on PostgreSQL, every committed
//! change of a session is announced through the database, and this relay
//! wakes the requests and event streams that wait for that session, and
//! the worker when a session is queued. On SQLite there are no other
//! processes and nothing to relay.

use tracing::{info, warn};

use crate::state::AppState;
use crate::store::records::Change;

/// Runs until shutdown.
pub async fn run(state: AppState) {
    let mut feed = loop {
        match state.store.changes().await {
            Ok(Some(feed)) => break feed,
            Ok(None) => return,
            Err(e) => {
                warn!(error = %e, "cannot listen for other processes' changes; trying again");
                tokio::select! {
                    _ = state.shutdown.cancelled() => return,
                    _ = tokio::time::sleep(std::time::Duration::from_millis(500)) => {}
                }
            }
        }
    };
    info!("listening for other processes' changes");
    loop {
        let change = tokio::select! {
            _ = state.shutdown.cancelled() => return,
            change = feed.next() => change,
        };
        match change {
            Change::Changed(id) => {
                // A scenario's join key may have been replaced there.
                state.keys.forget_joins(&id);
                state.live.changes.changed(&id);
            }
            Change::Queued(id) => {
                state.live.changes.changed(&id);
                state.wake.notify_one();
            }
            Change::Missed => {
                // Whatever happened meanwhile, every waiter reads again,
                // and every join key is looked up again.
                state.keys.forget_all_joins();
                state.live.changes.changed_all();
                state.wake.notify_one();
            }
        }
    }
}
