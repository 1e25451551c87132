//! The service's side of the core: request bytes through parsing and
//! validation (`validation`, `fuzz`), and imported model files (`imports`).
//! The core's own properties are in `crates/core/tests`.

mod fuzz;
mod imports;
mod validation;
