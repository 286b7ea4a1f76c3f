//! One entry point per fuzz target, so the cargo-fuzz targets (`fuzz/fuzz_targets/`) and the corpus
//! replay that every `cargo test` runs (`server/tests/it/fuzz_corpus.rs`) feed input to the same code
//! and cannot drift apart.
//!
//! Each entry takes the raw bytes, skips input that is not UTF-8 (every parser takes text), runs the
//! parser and checks what a refusal must say: its origin, line or code, and never nothing. A broken
//! check panics, which the fuzzer reports as a crash and the replay as a failed test. The targets of
//! the server and study crates are features (`protocol`, `study_file`), so a fuzz build of the
//! layout or session-log target compiles neither.

/// What one input did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// The input is not UTF-8, so no parser saw it.
    NotText,
    /// The parser accepted it.
    Accepted,
    /// The parser refused it with this error.
    Refused(String),
}

/// A refusal, which must say something.
fn refused(error: String) -> Outcome {
    assert!(!error.trim().is_empty(), "an empty error");
    Outcome::Refused(error)
}

/// The layout parser (`kitchen::Layout::parse`) on a `.layout` file: errors name the file.
pub fn layout(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::NotText;
    };
    match kitchen::Layout::parse("fuzz.layout", "fuzz", text) {
        Ok(_) => Outcome::Accepted,
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains("fuzz.layout"), "{e:?} does not name the file");
            refused(e)
        }
    }
}

/// The session-log reader, then the replay check on whatever it accepts (what `coach replay` runs
/// on files that may be cut off or edited): read errors name a line.
pub fn session_log(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::NotText;
    };
    match sessionlog::read(text) {
        Ok(log) => {
            // What the reader accepts, the replay check must judge without panicking.
            let _ = sessionlog::verify(&log);
            Outcome::Accepted
        }
        Err(e) => {
            assert!(e.line >= 1 || text.trim().is_empty(), "{e:?} names no line");
            refused(e.to_string())
        }
    }
}

/// The websocket protocol decoder on one text frame (what any client can send): errors carry a code.
#[cfg(feature = "protocol")]
pub fn protocol(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::NotText;
    };
    match server::protocol::parse_client(text, 4096) {
        Ok(_) => Outcome::Accepted,
        Err(e) => {
            assert!(!e.code.as_str().is_empty(), "{e:?} has no code");
            refused(e.message)
        }
    }
}

/// The study file parser and its checks on a TOML file: errors name the file.
#[cfg(feature = "study_file")]
pub fn study_file(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::NotText;
    };
    match study::StudyConfig::parse("fuzz.toml", text) {
        Ok(_) => Outcome::Accepted,
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains("fuzz.toml"), "{e:?} does not name the file");
            refused(e)
        }
    }
}
