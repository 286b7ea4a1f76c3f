//! A study's measures and statistics, as the paper reports them (issue 20): scores with 95%
//! Student-t CIs, the efficient strategy found from the game states, the human's share of the
//! reward, and the first condition against each other one (one-sided Welch t and Mann-Whitney U,
//! Hedges' g, participants per condition for 80% power).
//!
//! Pure: plain data in, plain data out, no I/O and no clock. Reading a study's data directory into
//! [`report::ParticipantMeasures`] is `study::results`' job; this crate only counts and tests.
//!
//! - [`stats`]: the statistics (distributions from `statrs`, cross-checked against scipy in
//!   `tests/scipy.rs`);
//! - [`strategy`]: stagings, counter pickups and staged pottings from a game's frames;
//! - [`report`]: `report.json`'s schema and [`report::compute`].

#![warn(missing_docs)]

pub mod report;
pub mod stats;
pub mod strategy;

pub use report::{compute, ParticipantMeasures, Report};
