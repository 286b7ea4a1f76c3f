//! The integration tests of `bots`, one test binary: each module was a file under `tests/`.
//!
//! The crate and its dependencies (tokio, axum, tract, ...) are linked once for all of them, not once
//! a file, which was most of a cold `cargo test`. A test is still named by its module: `cargo test -p bots --test it <module>::`. Files that
//! change the process for all their tests (a global allocator or log subscriber, an rlimit, the
//! environment) stay beside `it/` as binaries of their own. `.ci/consolidate-tests` writes this file
//! and moves new test files here; run it after adding one.

mod factory;
mod greedy_oracle;
mod onnx;
mod onnx_reference;
mod onnx_spatial;
mod passage;
mod scores;
mod teaching_kitchen;
