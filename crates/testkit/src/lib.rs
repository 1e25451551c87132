//! What the tests and benches of `implicit-goals` share: the real binary as
//! a server ([`server`]), throwaway PostgreSQL databases ([`postgres`]),
//! the example request bodies ([`fixtures`]), the scipy checks
//! ([`scipy`]) and a scenario's stats recounted from its sessions
//! ([`recount`]).
//!
//! The kit does not link the service: a test names the binary it starts
//! with `env!("CARGO_BIN_EXE_implicit-goals")`, which cargo sets only for
//! the service package's own tests and benches.

pub mod fixtures;
pub mod postgres;
pub mod recount;
pub mod scipy;
pub mod server;

/// A TCP port on 127.0.0.1 that was free a moment ago.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}
