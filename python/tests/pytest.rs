//! Builds the `coach-kitchen` wheel with maturin, installs it into the venv named by `COACH_PY_VENV`
//! (made by `.ci/run` from `python/requirements-test.txt`) and runs the package's pytest suite,
//! failing on any failure.
//!
//! On a laptop without that venv the test prints why and skips; when `CI` is set it fails. A slow
//! test: it runs with `COACH_SLOW=1` (`testdata::slow`). maturin
//! builds in the workspace's own `target/` with the `dev` profile, so it reuses the dependencies
//! `cargo test` already compiled (cargo holds no lock on `target/` while tests run).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The venv's directory, or `None` (after printing why) outside CI.
fn venv() -> Option<PathBuf> {
    let why = match std::env::var_os("COACH_PY_VENV") {
        Some(v) if Path::new(&v).join("bin/python").is_file() => return Some(PathBuf::from(v)),
        Some(v) => format!(
            "COACH_PY_VENV={} has no bin/python",
            Path::new(&v).display()
        ),
        None => "COACH_PY_VENV is not set".to_string(),
    };
    let msg = format!(
        "{why}: the Python package's tests need a venv with python/requirements-test.txt \
         (maturin, pytest, gymnasium, pettingzoo, overcooked-ai), as .ci/run makes"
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
fn pytest_suite_passes_against_a_freshly_built_wheel() {
    if !testdata::slow("building the wheel and running pytest") {
        return;
    }
    let Some(venv) = venv() else { return };
    let python = venv.join("bin/python");
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = crate_dir.join("..");
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let wheels = target.join("wheels-pytest");
    let _ = std::fs::remove_dir_all(&wheels);
    // The venv's bin first, so maturin and the interpreter it finds are the venv's.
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
            .arg(crate_dir.join("Cargo.toml"))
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
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(crate_dir.join("tests"))
            .current_dir(&root),
        "pytest python/tests",
    );
}
