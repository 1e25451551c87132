//! What runs beside the faces: start-up, the background tasks (the worker
//! that computes queued sessions, the sweeper of expired ones, the relay of
//! other processes' changes), logging and the signals that stop it all.

pub mod background;
pub mod changes;
pub mod expiry;
pub mod logging;
pub mod signals;
pub mod startup;
pub mod worker;
