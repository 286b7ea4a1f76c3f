//! The integration tests of `server`, one test binary: each module was a file under `tests/`.
//!
//! The crate and its dependencies (tokio, axum, tract, ...) are linked once for all of them, not once
//! a file, which was most of a cold `cargo test`. A test is still named by its module: `cargo test -p server --test it <module>::`. Files that
//! change the process for all their tests (a global allocator or log subscriber, an rlimit, the
//! environment) stay beside `it/` as binaries of their own. `.ci/consolidate-tests` writes this file
//! and moves new test files here; run it after adding one.

mod common;
mod study_support;

mod admin_guess;
mod admin_tables;
mod bad_files;
mod bad_input;
mod edge;
mod fuzz_corpus;
mod games;
mod handshake;
mod onnx_robot;
mod prop_protocol;
mod protocol_edges;
mod reconnect;
mod slow_clients;
mod soak;
mod study_access;
mod study_flood;
mod study_full;
mod study_identity;
mod study_journey;
mod study_pairs;
mod study_resume;
mod study_security;
mod study_skip;
mod study_turns;
mod study_tutorial;
mod two_people;
mod wire_schema;
