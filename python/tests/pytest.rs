//! Builds the `coach-kitchen` wheel with maturin, installs it into the venv named by `COACH_PY_VENV`
//! (made by `.ci/run` from `python/requirements-test.txt`) and runs the package's pytest suite,
//! failing on any failure.
//!
//! On a laptop without that venv the test prints why and skips; when `CI` is set it fails. The wheel
//! is built by `testdata::wheel` (maturin, `dev` profile, in the workspace's target dir, reusing what
//! `cargo test` already compiled), shared with the training runs.
//! A slow test: it runs with `COACH_SLOW=1` (`testdata::slow`).

use std::process::Command;
use testdata::wheel;

#[test]
fn pytest_suite_passes_against_a_freshly_built_wheel() {
    if !testdata::slow("building the wheel and running pytest") {
        return;
    }
    let Some(venv) = wheel::venv(
        "COACH_PY_VENV",
        "the Python package's tests need a venv with python/requirements-test.txt \
         (maturin, pytest, gymnasium, pettingzoo, overcooked-ai)",
    ) else {
        return;
    };
    let python = wheel::install(&venv);
    let root = testdata::repo_root();
    wheel::run(
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(root.join("python/tests"))
            .current_dir(&root),
        "pytest python/tests",
    );
}
