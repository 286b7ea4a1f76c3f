//! The switch for the slow tests: long soaks, browsers, Python builds and training, big rehearsals.
//!
//! `cargo test --workspace` runs every test's short version in about two minutes warm; the slow ones
//! run when `COACH_SLOW=1` is set (the README's test command and `.ci/run` set it). Under `CI` they run
//! unless `COACH_SLOW=0`, so CI can never pass by leaving them out.

/// Whether the slow tests run: `COACH_SLOW=1`, or `CI` set without `COACH_SLOW=0`.
pub fn slow_enabled() -> bool {
    match std::env::var("COACH_SLOW").ok().as_deref() {
        Some("0") => false,
        Some(_) => true,
        None => std::env::var_os("CI").is_some(),
    }
}

/// Whether the slow test `what` runs; when it does not, prints that it was left out and how to run it.
pub fn slow(what: &str) -> bool {
    if slow_enabled() {
        return true;
    }
    eprintln!(
        "skipping the slow test {what}: COACH_SLOW=1 runs it (the README's test command does)"
    );
    false
}
