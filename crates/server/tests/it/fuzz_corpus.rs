//! Replays every file of `fuzz/corpus/<target>/` through the same entry point as the cargo-fuzz
//! target of that name (`fuzzing::<target>`, which fuzz/fuzz_targets/ call too), so every `cargo test`
//! runs the corpus on stable: no input may panic, and every refusal must say where (origin, line or
//! code; the entries check it). The targets parse input of four crates; they are replayed here, in
//! one place, because the server is the crate that depends on all four. A longer fuzz run is
//! `.ci/fuzz SECONDS`.

use fuzzing::Outcome;
use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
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
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect()
}

/// Runs the target's entry on every file; a panic fails the test naming the file. Returns
/// (accepted, refused); input that is not UTF-8 is skipped by the entry, as by the fuzz target.
fn replay(target: &str, entry: fn(&[u8]) -> Outcome) -> (usize, usize) {
    let (mut ok, mut refused) = (0, 0);
    for (path, bytes) in corpus(target) {
        let got = std::panic::catch_unwind(|| entry(&bytes));
        match got {
            Err(_) => panic!("{target}: {} panics", path.display()),
            Ok(Outcome::NotText) => {}
            Ok(Outcome::Accepted) => ok += 1,
            Ok(Outcome::Refused(e)) => {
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
    let (ok, refused) = replay("protocol", fuzzing::protocol);
    assert!(
        ok > 0 && refused > 0,
        "the corpus has good and bad messages"
    );
}

#[test]
fn layout_corpus() {
    let (ok, refused) = replay("layout", fuzzing::layout);
    assert!(ok >= 6 && refused > 0, "{ok} accepted");
}

#[test]
fn study_file_corpus() {
    let (ok, refused) = replay("study_file", fuzzing::study_file);
    assert!(ok >= 1 && refused > 0, "{ok} accepted");
}

#[test]
fn session_log_corpus() {
    let (ok, refused) = replay("session_log", fuzzing::session_log);
    assert!(ok >= 4 && refused > 0, "{ok} accepted");
}

#[test]
fn the_entries_check_what_a_refusal_says() {
    assert_eq!(fuzzing::layout(&[0xff, 0xfe]), Outcome::NotText);
    let Outcome::Refused(e) = fuzzing::layout(b"not a layout") else {
        panic!("garbage accepted as a layout");
    };
    assert!(e.contains("fuzz.layout"), "{e}");
    let Outcome::Refused(e) = fuzzing::study_file(b"[study]\nname = 3\n") else {
        panic!("a bad study file accepted");
    };
    assert!(e.contains("fuzz.toml"), "{e}");
    assert!(matches!(
        fuzzing::protocol(b"{\"type\": \"nope\"}"),
        Outcome::Refused(_)
    ));
    assert!(matches!(
        fuzzing::session_log(b"{\"not\": \"a header\"}\n"),
        Outcome::Refused(_)
    ));
}
