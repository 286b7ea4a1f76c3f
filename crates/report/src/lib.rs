//! How the shell reports to a person, in one place for the server and the cli.
//!
//! Two rules that must read the same wherever a figure or an error is printed: an error is shown with
//! its causes on one line, each once ([`Chain`]), and every quantile is the nearest-rank one
//! ([`quantile`], [`nearest_rank`]). Both the server (layer 3) and the cli (layer 4) print these, so the
//! rules live in this dependency-free layer-0 crate rather than in either of them.

mod chain;
mod quantile;

pub use chain::Chain;
pub use quantile::{nearest_rank, quantile, weighted_quantile};
