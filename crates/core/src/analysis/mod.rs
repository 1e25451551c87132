//! The whole pipeline for one session: candidates, `B0`, maximal sets,
//! expected costs, and then, for any set of answers, the next query or the
//! outcome with its checked policy. One file per part: the [`planner`]
//! that runs it, the [`record`] of an analysis, a step's [`outcome`], the
//! [`warnings`] it finds, the [`progress`] a monitor sees and the
//! [`errors`] it fails with.

pub mod errors;
pub mod outcome;
pub mod planner;
pub mod progress;
pub mod record;
pub mod warnings;
