//! How the shell reports to a person, in one place for the server and the cli.
//!
//! Two rules that must read the same wherever a figure or an error is printed: an error is shown with
//! its causes on one line, each once ([`Chain`]), and every quantile is the nearest-rank one
//! ([`quantile`], [`nearest_rank`]). A third is how a CSV cell is written so that a spreadsheet opening an
//! export runs no formula ([`safe_cell`]). Both the server (layer 3) and the cli (layer 4) print these, so the
//! rules live in this dependency-free layer-0 crate rather than in either of them.

mod chain;
mod csv_cell;
mod quantile;

pub use chain::Chain;
pub use csv_cell::{safe_cell, unescape_cell};
pub use quantile::{buckets_quantile_ms, nearest_rank, quantile, weighted_quantile};
