//! Builds the `coach-kitchen` wheel and installs it into a test venv.
//!
//! Two test binaries run Python against the package: `python/tests/pytest.rs` (the package's pytest
//! suite, in `COACH_PY_VENV`) and `crates/cli/tests/python_training.rs` (the real training runs, in
//! `COACH_TRAIN_VENV`). Both need the same steps, so they live here once: find the venv (skip
//! outside CI, fail under `CI`), build the wheel with maturin in the workspace's target dir with the
//! `dev` profile, and `pip install` it into the venv (cargo holds no lock on the target dir while
//! tests run).
//!
//! The build reuses what `cargo test --workspace` already compiled: the `dev` and `test` profiles
//! are the same (the workspace's Cargo.toml), and `python/Cargo.toml` turns on the features the
//! workspace build gives this crate's dependencies, so only pyo3 (maturin adds its
//! `extension-module` feature), numpy and the crate itself compile again.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The venv `var` names, or `None` (after printing why) when it is unset or has no `bin/python`
/// outside CI; `needs` says what the venv must hold.
///
/// Panics when the venv is missing and `CI` is set.
pub fn venv(var: &str, needs: &str) -> Option<PathBuf> {
    let why = match std::env::var_os(var) {
        Some(v) if Path::new(&v).join("bin/python").is_file() => return Some(PathBuf::from(v)),
        Some(v) => format!("{var}={} has no bin/python", Path::new(&v).display()),
        None => format!("{var} is not set"),
    };
    let msg = format!("{why}: {needs}, as .ci/run makes");
    if std::env::var_os("CI").is_some() {
        panic!("{msg} (CI is set, so this is a failure)");
    }
    eprintln!("skipping: {msg}");
    None
}

/// Runs `cmd` to completion, panicking with `what` if it cannot start or fails.
pub fn run(cmd: &mut Command, what: &str) {
    eprintln!("running {what}: {cmd:?}");
    let t0 = Instant::now();
    let status = cmd
        .status()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    assert!(status.success(), "{what} failed ({status})");
    eprintln!("{what}: done in {:.1} s", t0.elapsed().as_secs_f64());
}

/// `maturin` from the venv's `bin`, else the first one on `PATH` (a venv that sees another one's
/// packages through a `.pth` file has no scripts of its own).
fn maturin(venv: &Path) -> PathBuf {
    let own = venv.join("bin/maturin");
    if own.is_file() {
        return own;
    }
    std::env::var_os("PATH")
        .and_then(|p| {
            std::env::split_paths(&p)
                .map(|d| d.join("maturin"))
                .find(|m| m.is_file())
        })
        .unwrap_or_else(|| {
            panic!(
                "maturin: not in {} nor on PATH (pip install \"maturin>=1.7,<2\" into the venv)",
                venv.join("bin").display()
            )
        })
}

/// Builds the `coach-kitchen` wheel (maturin, `dev` profile, for the venv's interpreter) into
/// `<target>/wheels/<venv name>/` and installs it into `venv` (`--no-deps --force-reinstall`);
/// returns the venv's interpreter.
pub fn install(venv: &Path) -> PathBuf {
    let python = venv.join("bin/python");
    let root = crate::repo_root();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let name = venv.file_name().unwrap_or(venv.as_os_str());
    let wheels = target.join("wheels").join(name);
    let _ = std::fs::remove_dir_all(&wheels);
    // The environment cargo sees is the same for every venv, so the second venv's build is cargo
    // finding everything fresh: PATH is left alone, and the interpreter is named by the real file
    // behind the venv's `bin/python` (the venvs of one base Python share it). maturin hands it to
    // pyo3's build script as PYO3_PYTHON, and that script reruns (then pyo3, numpy and this crate
    // compile again) when PYO3_PYTHON or PATH changes. The abi3 wheel is the same for either.
    let interpreter = std::fs::canonicalize(&python).unwrap_or_else(|_| python.clone());
    run(
        Command::new(maturin(venv))
            .args(["build", "--profile", "dev", "--interpreter"])
            .arg(&interpreter)
            .arg("--manifest-path")
            .arg(root.join("python/Cargo.toml"))
            .arg("--out")
            .arg(&wheels)
            .env("CARGO_TARGET_DIR", &target),
        "maturin build",
    );
    let wheel = std::fs::read_dir(&wheels)
        .unwrap_or_else(|e| panic!("maturin's output {}: {e}", wheels.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .unwrap_or_else(|| panic!("maturin built no wheel in {}", wheels.display()));
    run(
        Command::new(&python)
            .args(["-m", "pip", "install", "-q", "--disable-pip-version-check"])
            .args(["--no-deps", "--force-reinstall"])
            .arg(&wheel),
        "pip install the wheel",
    );
    python
}
