//! Replays every file of `fuzz/corpus/<target>/` through the same entry point as the cargo-fuzz
//! target of that name (fuzz/fuzz_targets/), so every `cargo test` runs the corpus on stable: no
//! input may panic, and every refusal must say where (origin, line or code). The targets parse
//! input of four crates; they are replayed here, in one place, because the server is the crate
//! that depends on all four. A longer fuzz run is `.ci/fuzz SECONDS`.

use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(
        files.len() >= 20,
        "{}: only {} seed files",
        dir.display(),
        files.len()
    );
    files
        .into_iter()
        .filter_map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            // The targets skip input that is not UTF-8, as every entry point takes text.
            String::from_utf8(bytes).ok().map(|t| (p, t))
        })
        .collect()
}

/// Runs `f` on every file; a panic fails the test naming the file. Returns (accepted, refused).
fn replay(target: &str, f: impl Fn(&str) -> Result<(), String>) -> (usize, usize) {
    let (mut ok, mut refused) = (0, 0);
    for (path, text) in corpus(target) {
        let got = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&text)));
        match got {
            Err(_) => panic!("{target}: {} panics", path.display()),
            Ok(Ok(())) => ok += 1,
            Ok(Err(e)) => {
                assert!(!e.trim().is_empty(), "{}: an empty error", path.display());
                refused += 1;
            }
        }
    }
    println!("{target}: {ok} accepted, {refused} refused");
    (ok, refused)
}

#[test]
fn protocol_corpus() {
    let (ok, refused) = replay("protocol", |t| {
        server::protocol::parse_client(t, 4096)
            .map(drop)
            .map_err(|e| {
                assert!(!e.code.as_str().is_empty(), "{e:?} has no code");
                e.message
            })
    });
    assert!(
        ok > 0 && refused > 0,
        "the corpus has good and bad messages"
    );
}

#[test]
fn layout_corpus() {
    let (ok, refused) = replay("layout", |t| {
        kitchen::Layout::parse("fuzz.layout", "fuzz", t)
            .map(drop)
            .map_err(|e| {
                let e = e.to_string();
                assert!(e.contains("fuzz.layout"), "{e:?} does not name the file");
                e
            })
    });
    assert!(ok >= 6 && refused > 0, "{ok} accepted");
}

#[test]
fn study_file_corpus() {
    let (ok, refused) = replay("study_file", |t| {
        study::StudyConfig::parse("fuzz.toml", t)
            .map(drop)
            .map_err(|e| {
                let e = e.to_string();
                assert!(e.contains("fuzz.toml"), "{e:?} does not name the file");
                e
            })
    });
    assert!(ok >= 1 && refused > 0, "{ok} accepted");
}

#[test]
fn session_log_corpus() {
    let (ok, refused) = replay("session_log", |t| match sessionlog::read(t) {
        Ok(log) => {
            // What the reader accepts, the replay check must judge without panicking.
            let _ = sessionlog::verify(&log);
            Ok(())
        }
        Err(e) => {
            assert!(e.line >= 1 || t.trim().is_empty(), "{e:?} names no line");
            Err(e.to_string())
        }
    });
    assert!(ok >= 4 && refused > 0, "{ok} accepted");
}
