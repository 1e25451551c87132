//! The planning core of implicit-goals: pure functions over plain data, no
//! I/O. It depends on serde, thiserror, petgraph and rustc-hash only, so the
//! compiler keeps the service (HTTP, store, async runtime) out of it.
//!
//! One file per idea of the paper "Inferring Implicit Goals Across Differing
//! Task Models": the wire types ([`input`]), the dense model ([`mdp`]), grids
//! ([`grid`]), other tools' forms ([`import`]), validation ([`fields`], [`model`], [`options`]), bottlenecks
//! ([`bottlenecks`]), candidate sets ([`sets`]), the goal-avoiding region ([`regions`]), the limits of
//! a computation ([`budget`]), the product model and ordered policies'
//! chains ([`product`]), their values ([`values`]), visiting orders
//! ([`ordering`]), the independent policy check ([`policy_check`]), how a policy behaves
//! for people ([`behaviour`]),
//! achievability and maximal sets ([`achievability`]), the query strategy
//! ([`strategy`]) and the pipeline that ties them together ([`analysis`]).

#![deny(missing_docs)]

pub mod achievability;
pub mod analysis;
pub mod behaviour;
pub mod bottlenecks;
pub mod budget;
pub mod fields;
pub mod grid;
pub mod import;
pub mod input;
pub mod mdp;
pub mod ordering;
pub mod policy_check;
pub mod product;
pub mod regions;
pub mod sets;
pub mod sizes;
pub mod strategy;
pub mod validate;
pub mod values;

pub use analysis::{Analysis, Outcome, Phase, PlanError, Planner, Step, Stopped};
pub use budget::Budget;
pub use fields::FieldError;
pub use input::{Achievement, SessionRequest, StrategyKind};
pub use sizes::SizeLimits;
pub use validate::task::Task;
