//! The service's side of the core: request bytes through parsing and
//! validation (`validation`, `fuzz`), and the bench's baseline, the paper's
//! method, against the fast path (`baseline`). The core's own properties are
//! in `crates/core/tests`.

mod baseline;
mod fuzz;
mod imports;
mod validation;
