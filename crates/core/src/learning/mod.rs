//! A prior learned from people: their true implicit subgoals as a mixture
//! of classes, each wanting every candidate independently ([`mixture`]),
//! and its fit to the answers of finished sessions ([`fit`]).
//!
//! Pure functions over candidate indices; the query strategy reads a
//! [`Mixture`] through its posterior predictive
//! (`strategy::QuerySolver`).

pub mod fit;
pub mod mixture;

pub use fit::{fit, fit_classes, ClassFit, Fit};
pub use mixture::Mixture;
