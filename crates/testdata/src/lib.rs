//! Finds the read-only reference data that sits beside the repository (`../shared`).
//!
//! Tests that need it call [`shared`] or [`reference`]. On a developer's laptop without the data the
//! test prints why and skips (the helpers return `None`); when the `CI` variable is set, a missing
//! directory is a failure, so CI can never pass by silently skipping.

#![warn(missing_docs)]

pub mod alloc;
mod json;
mod slow;
pub mod study_file;
pub mod wheel;

pub use json::json_diff;
pub use slow::{slow, slow_enabled};

use std::path::{Path, PathBuf};

/// The repository root (two levels above this crate).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("repository root exists")
}

/// `../shared` beside the repository, or `None` (after printing why) when absent outside CI.
///
/// Panics when absent and `CI` is set.
pub fn shared() -> Option<PathBuf> {
    let dir = repo_root().join("../shared");
    if dir.is_dir() {
        return Some(dir);
    }
    let why = format!(
        "reference data not found at {}: this test replays the Python reference's recordings kept in ../shared",
        dir.display()
    );
    if std::env::var_os("CI").is_some() {
        panic!("{why} (CI is set, so this is a failure)");
    }
    eprintln!("skipping: {why}");
    None
}

/// `../shared/reference/<rel>`, or `None` when the shared data is absent outside CI.
pub fn reference(rel: &str) -> Option<PathBuf> {
    shared().map(|d| d.join("reference").join(rel))
}

/// Every `.layout` file of the repository's `layouts/` and, when `../shared` is there, of the
/// reference's, as `(file stem, text)`, each directory's files in name order.
pub fn layout_files() -> Vec<(String, String)> {
    let mut dirs = vec![repo_root().join("layouts")];
    dirs.extend(reference("overcooked_ai/layouts"));
    let mut out = Vec::new();
    for dir in dirs {
        let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("layout dir entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "layout"))
            .map(|p| {
                let text =
                    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                (p.file_stem().unwrap().to_string_lossy().into_owned(), text)
            })
            .collect();
        files.sort();
        out.extend(files);
    }
    out
}

/// Whether an external tool is on PATH; when absent, prints why and returns false, or panics under CI.
pub fn require_tool(tool: &str, why: &str) -> bool {
    let found = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
        .unwrap_or(false);
    if found {
        return true;
    }
    let msg = format!("`{tool}` not found on PATH: {why}");
    if std::env::var_os("CI").is_some() {
        panic!("{msg} (CI is set, so this is a failure)");
    }
    eprintln!("skipping: {msg}");
    false
}

/// The Python interpreter (`COACH_PYTHON`, else `python3`) after running the probe `code` with it, and
/// what the probe printed; `None` (after printing why) when the probe fails outside CI.
///
/// Panics when the probe fails and `CI` is set. `why` says what the test needs Python for.
pub fn python_probe(code: &str, why: &str) -> Option<(String, String)> {
    let py = std::env::var("COACH_PYTHON").unwrap_or_else(|_| "python3".into());
    let failure = match std::process::Command::new(&py).args(["-c", code]).output() {
        Ok(o) if o.status.success() => {
            return Some((py, String::from_utf8_lossy(&o.stdout).trim().to_string()))
        }
        Ok(o) => String::from_utf8_lossy(&o.stderr)
            .lines()
            .last()
            .unwrap_or("")
            .to_string(),
        Err(e) => e.to_string(),
    };
    let msg = format!(
        "`{py}` cannot run `{code}` ({failure}): {why}; install tests/python/requirements.txt into a \
         venv (as .ci/run does) and set COACH_PYTHON to its python"
    );
    if std::env::var_os("CI").is_some() {
        panic!("{msg} (CI is set, so this is a failure)");
    }
    eprintln!("skipping: {msg}");
    None
}

/// The Python interpreter if it imports `modules` (comma-separated, as in an `import` line); see
/// [`python_probe`].
pub fn python(modules: &str, why: &str) -> Option<String> {
    python_probe(&format!("import {modules}"), why).map(|(py, _)| py)
}
