//! The test kit that drives a running coach server from outside, over loopback sockets.
//!
//! It exists so the production `server` library holds only the server: the clients that test it,
//! load it and attack it live here, and speak to it only through the network (this crate depends on
//! no server code, so what it measures is what a browser or an attacker would see).
//!
//! Layout:
//! - [`client`]: a small HTTP/1.1 and websocket client (the bytes through `http1`), used by the
//!   server's and the cli's integration tests, `coach study simulate` and the load test; each
//!   connection may be bound to a chosen local source address ([`client::tcp`]).
//! - [`abuse`]: hostile traffic (session floods, idle and slow sockets, fuzzed messages, slow
//!   bodies) that the soak test and `coach loadtest` share.
//! - [`figures`]: the load test's [`figures::Report`] and the `/metrics` snapshots it reads, typed.
//! - [`loadtest`]: the engine of `coach loadtest` ([`loadtest::Plan`] → one [`figures::Report`]): simulated
//!   players, spread over many loopback source addresses so a server's per-address limits see
//!   them as the many participants they stand for.

pub mod abuse;
pub mod client;
pub mod figures;
pub mod loadtest;
