//! Deletes expired sessions in the background. Expired sessions are
//! already invisible to the API (the store filters them); this reclaims
//! their space and keeps the table to its cap.

use std::time::Duration;

use tracing::{error, info};

use crate::state::AppState;

/// Runs until shutdown, sweeping a few times per session lifetime (at
/// least every minute, also without a lifetime: sessions stored under an
/// earlier setting may carry one) and once at start.
pub async fn run(state: AppState) {
    let interval = state
        .settings
        .session_ttl
        .map_or(Duration::from_secs(60), |ttl| {
            (ttl / 4).clamp(Duration::from_millis(50), Duration::from_secs(60))
        });
    loop {
        match state.store.evict_expired().await {
            Ok(0) => {}
            Ok(evicted) => info!(sessions = evicted, "expired sessions deleted"),
            Err(e) => error!(error = %e, "cannot delete expired sessions"),
        }
        tokio::select! {
            _ = state.shutdown.cancelled() => return,
            _ = tokio::time::sleep(interval) => {}
        }
    }
}
