//! What a computation's monitor sees of it, and how the monitor stops it.

/// The phase a computation is in (`progress.phase`, docs/api.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Dominators per human model.
    Bottlenecks,
    /// Singleton tests and the maximal-set search.
    Achievability,
    /// Expected costs of the strategies.
    Strategy,
}

/// A monitor asked the computation to stop (time budget, shutdown).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Stopped(pub String);
