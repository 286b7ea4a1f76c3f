//! The integration tests of `cli`, one test binary: each module was a file under `tests/`.
//!
//! The crate and its dependencies (tokio, axum, tract, ...) are linked once for all of them, not once
//! a file, which was most of a cold `cargo test`. A test is still named by its module: `cargo test -p cli --test it <module>::`. Files that
//! change the process for all their tests (a global allocator or log subscriber, an rlimit, the
//! environment) stay beside `it/` as binaries of their own. `.ci/consolidate-tests` writes this file
//! and moves new test files here; run it after adding one.

mod common;

mod closed_loop;
mod encode;
mod export;
mod export_human;
mod loadtest;
mod model_cards;
mod onnx;
mod play;
mod python_training;
mod rehearsal;
mod replay;
mod rollout;
mod study;
mod teacher;
mod train_bc;
