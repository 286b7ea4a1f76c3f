//! Real training runs in CI: builds the `coach-kitchen` wheel into the training venv named by
//! `COACH_TRAIN_VENV` (made by `.ci/run` from `python/requirements-train.txt`: torch,
//! stable-baselines3, ray[rllib]) and runs `python/tests_train/` with pytest. Those tests train SB3
//! PPO and RLlib PPO on cramped_room for a few thousand steps, export each to ONNX and load it with
//! this crate's `coach play` (`COACH_BIN`), and check that SB3 self-play beats random play within a
//! stated budget; `test_zoo.py` runs the zoo's training script (`models/train/train_ppo.py`) on a
//! tiny budget.
//!
//! On a laptop without that venv the test prints why and skips; when `CI` is set it fails. A slow
//! test (about 4 minutes): it runs with `COACH_SLOW=1` (`testdata::slow`).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The venv's directory, or `None` (after printing why) outside CI.
fn venv() -> Option<PathBuf> {
    let why = match std::env::var_os("COACH_TRAIN_VENV") {
        Some(v) if Path::new(&v).join("bin/python").is_file() => return Some(PathBuf::from(v)),
        Some(v) => format!(
            "COACH_TRAIN_VENV={} has no bin/python",
            Path::new(&v).display()
        ),
        None => "COACH_TRAIN_VENV is not set".to_string(),
    };
    let msg = format!(
        "{why}: the training tests need a venv with python/requirements-train.txt \
         (torch, stable-baselines3, ray[rllib], maturin, pytest), as .ci/run makes"
    );
    if std::env::var_os("CI").is_some() {
        panic!("{msg} (CI is set, so this is a failure)");
    }
    eprintln!("skipping: {msg}");
    None
}

fn run(cmd: &mut Command, what: &str) {
    eprintln!("running {what}: {cmd:?}");
    let status = cmd
        .status()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    assert!(status.success(), "{what} failed ({status})");
}

#[test]
fn sb3_and_rllib_train_export_and_play_in_coach() {
    if !testdata::slow("training SB3 and RLlib PPO") {
        return;
    }
    let Some(venv) = venv() else { return };
    let python = venv.join("bin/python");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let manifest = root.join("python/Cargo.toml");
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let wheels = target.join("wheels-train");
    let _ = std::fs::remove_dir_all(&wheels);
    let mut path = vec![venv.join("bin")];
    path.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    let path = std::env::join_paths(path).expect("PATH entries are joinable");
    run(
        Command::new(venv.join("bin/maturin"))
            .args(["build", "--profile", "dev", "--interpreter"])
            .arg(&python)
            .arg("--manifest-path")
            .arg(&manifest)
            .arg("--out")
            .arg(&wheels)
            .env("CARGO_TARGET_DIR", &target)
            .env("PATH", &path),
        "maturin build",
    );
    let wheel = std::fs::read_dir(&wheels)
        .expect("maturin wrote its output directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .expect("maturin built a wheel");
    run(
        Command::new(&python)
            .args(["-m", "pip", "install", "-q", "--disable-pip-version-check"])
            .args(["--no-deps", "--force-reinstall"])
            .arg(&wheel),
        "pip install the wheel",
    );
    run(
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-s", "-p", "no:cacheprovider"])
            .arg(root.join("python/tests_train"))
            .env("COACH_BIN", env!("CARGO_BIN_EXE_coach"))
            .env("RAY_DISABLE_USAGE_STATS", "1")
            .current_dir(&root),
        "pytest python/tests_train",
    );
}
