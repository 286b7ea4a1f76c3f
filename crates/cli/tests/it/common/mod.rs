//! Helpers the `coach` end-to-end tests share: running the built binary, fresh scratch directories,
//! and the greedy game on cramped_room that most log tests start from.

// Each test file is its own crate and uses a subset of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// Runs the built `coach` binary with `args` and collects its output.
pub fn coach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coach"))
        .args(args)
        .output()
        .expect("coach runs")
}

/// The standard error of a run, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `coach ARGS`, which must succeed, and returns its standard output.
pub fn ok(args: &[&str]) -> String {
    let out = coach(args);
    assert!(
        out.status.success(),
        "coach {args:?} failed: {}",
        stderr(&out)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// A fresh, empty scratch directory `suite/name` under cargo's per-target temporary directory.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(suite)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Plays greedy against greedy on cramped_room for `horizon` steps (plus any `extra` play
/// arguments) into the session log `log`.
pub fn play_greedy(log: &Path, horizon: u32, extra: &[&str]) {
    let horizon = horizon.to_string();
    let mut args = vec![
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        "greedy,greedy",
        "--horizon",
        &horizon,
        "--out",
        log.to_str().unwrap(),
    ];
    args.extend(extra);
    ok(&args);
}

/// The records of a session log, one JSON value per line.
pub fn json_lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `coach export --to human-trials-csv DATA OUT`, which must succeed; the games coach reads back.
pub fn export_human_trials(data: &Path, out: &Path) -> Vec<trajectories::HumanGame> {
    ok(&[
        "export",
        "--to",
        "human-trials-csv",
        data.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(out).unwrap();
    trajectories::human_trials_from_csv(&text).expect("coach reads its export back")
}
