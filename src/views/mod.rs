//! The bodies the service answers with, rendered from the planning core's
//! results through a session's [`lexicon`]: the session body and each of
//! its parts, the questions, the policies, the options echo, the words of
//! warnings, the study data and the tallies its stats are made of.

pub mod body;
pub mod conditions;
pub mod lexicon;
pub mod options;
pub mod policy;
pub mod question;
pub mod results;
pub mod scenario;
pub mod status;
pub mod step;
pub mod study;
pub mod tallies;
pub mod warnings;
