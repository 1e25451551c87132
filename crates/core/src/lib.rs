//! The planning core of implicit-goals: pure functions over plain data, no
//! I/O. It depends on serde, thiserror, petgraph and rustc-hash only, so the
//! compiler keeps the service (HTTP, store, async runtime) out of it.
//!
//! One file per idea of the paper "Inferring Implicit Goals Across Differing
//! Task Models": the wire types ([`input`], other tools' forms included),
//! the reading of JSON of one shape ([`shapes`]), the JSON pointers of
//! rejected fields and warnings ([`fields`]), a request's size limits
//! ([`sizes`]), the bounds of a computation ([`budget`]), candidate sets
//! ([`sets`]), a prior learned from people's answers ([`learning`]), the
//! dense model ([`mdp`]), strongly connected components (`components`) and
//! a dense linear solve (`dense`); grids ([`grid`]), the goal-avoiding
//! region ([`regions`]), other tools' forms read into the tabular one
//! ([`import`]); validation, from a request to a task ([`validate`]);
//! bottlenecks ([`bottlenecks`]), values ([`values`]), visiting orders
//! ([`ordering`]), the product model and ordered policies' chains
//! ([`product`]), the independent policy check ([`policy_check`]), how a
//! policy behaves for people ([`behaviour`]), achievability
//! ([`achievability`]), the maximal sets ([`maximal`]), the query strategy
//! ([`strategy`]); and the pipeline that ties them together
//! ([`analysis`]).
//!
//! Imports run one way, up the rows that the README's Layout section
//! draws; `tests/layers.rs` holds the modules to that drawing.
//!
//! The re-exports below are the crate's entry for its users; inside the
//! crate every item is named by the module that defines it.

#![deny(missing_docs)]

pub mod achievability;
pub mod analysis;
pub mod behaviour;
pub mod bottlenecks;
pub mod budget;
mod components;
mod dense;
pub mod fields;
pub mod grid;
pub mod import;
pub mod input;
pub mod learning;
pub mod maximal;
pub mod mdp;
pub mod ordering;
pub mod policy_check;
pub mod product;
pub mod regions;
pub mod sets;
pub mod shapes;
pub mod sizes;
pub mod strategy;
pub mod validate;
pub mod values;

pub use analysis::errors::PlanError;
pub use analysis::outcome::{Outcome, Step};
pub use analysis::planner::Planner;
pub use analysis::progress::{Phase, Stopped};
pub use analysis::record::Analysis;
pub use budget::Budget;
pub use fields::FieldError;
pub use input::{Achievement, SessionRequest, StrategyKind};
pub use sizes::SizeLimits;
pub use validate::task::Task;
