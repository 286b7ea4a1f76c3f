//! ARCHITECTURE.md's layering and pure-core invariants, checked against the workspace's own files.
//!
//! Layering: a crate's `[dependencies]` name only workspace crates on lower layers, and inside layer 0
//! only along the arrows `bots ─► encodings ─► planner ─► kitchen`. Pure core: the kitchen, planner,
//! encodings, bots, teacher, teaching and bc sources name no file, network, process, environment or
//! clock API. A new crate fails the test until it is given a layer here and in ARCHITECTURE.md.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every workspace crate's layer, as ARCHITECTURE.md draws it (`e2e` and `testdata` are test support:
/// `e2e` sits beside the server it drives, `testdata` at the bottom).
const LAYERS: &[(&str, u8)] = &[
    ("kitchen", 0),
    ("planner", 0),
    ("encodings", 0),
    ("bots", 0),
    ("teacher", 0),
    ("policyfile", 0),
    ("plot", 0),
    ("report", 0),
    ("http1", 0),
    ("analysis", 0),
    ("testdata", 0),
    ("layouts", 1),
    ("sessionlog", 1),
    ("trajectories", 1),
    ("teaching", 1),
    ("bc", 1),
    ("study", 2),
    ("server", 3),
    ("e2e", 3),
    ("cli", 4),
];

/// Layer 0's arrows, lowest first: each may use the ones before it; other layer-0 crates use none.
const ARROWS: &[&str] = &["kitchen", "planner", "encodings", "bots"];

/// The crates that do no I/O and read no clock.
const PURE_CORE: &[&str] = &[
    "kitchen",
    "planner",
    "encodings",
    "bots",
    "teacher",
    "teaching",
    "bc",
    "trajectories",
];

/// Names of I/O and clock APIs a pure crate's code must not use.
const IMPURE: &[&str] = &[
    "std::fs",
    "std::net",
    "std::process",
    "std::env",
    "std::time::Instant",
    "Instant::now",
    "SystemTime",
    "File::open",
    "File::create",
    "tokio",
];

fn crates_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The workspace crates named in a manifest's `[dependencies]` (not dev- or build-dependencies).
fn workspace_deps(manifest: &str, workspace: &BTreeMap<&str, u8>) -> Vec<String> {
    let mut section = String::new();
    let mut deps = Vec::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line.to_string();
            continue;
        }
        let is_deps = section == "[dependencies]"
            || (section.starts_with("[target.") && section.ends_with(".dependencies]"));
        if let Some((name, _)) = line.split_once('=') {
            let name = name.trim();
            if is_deps && workspace.contains_key(name) {
                deps.push(name.to_string());
            }
        }
    }
    deps
}

/// The lines of `code` (comments cut off) that name an [`IMPURE`] API, as `line: api`.
fn impure_uses(code: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (i, line) in code.lines().enumerate() {
        let code = line.split("//").next().unwrap_or_default();
        for api in IMPURE.iter().filter(|api| code.contains(*api)) {
            found.push(format!("{}: {api}", i + 1));
        }
    }
    found
}

#[test]
fn crates_use_only_lower_layers_and_layer_zero_follows_the_arrows() {
    let layers: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let mut broken = Vec::new();
    for entry in std::fs::read_dir(crates_dir()).expect("crates/") {
        let dir = entry.expect("crates/ entry").path();
        let Ok(text) = std::fs::read_to_string(dir.join("Cargo.toml")) else {
            continue;
        };
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let Some(&layer) = layers.get(name.as_str()) else {
            broken.push(format!(
                "crates/{name} has no layer (add it to LAYERS and ARCHITECTURE.md)"
            ));
            continue;
        };
        for dep in workspace_deps(&text, &layers) {
            let dep_layer = layers[dep.as_str()];
            let ok = if layer == 0 && dep_layer == 0 {
                let pos = |c: &str| ARROWS.iter().position(|a| *a == c);
                matches!((pos(&name), pos(&dep)), (Some(a), Some(b)) if b < a)
            } else {
                dep_layer < layer
            };
            if !ok {
                broken.push(format!(
                    "{name} (layer {layer}) uses {dep} (layer {dep_layer})"
                ));
            }
        }
    }
    assert!(broken.is_empty(), "layering broken:\n{}", broken.join("\n"));
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("dir entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_pure_core_names_no_io_or_clock_api() {
    let mut found = Vec::new();
    for name in PURE_CORE {
        let mut files = Vec::new();
        sources(&crates_dir().join(name).join("src"), &mut files);
        assert!(!files.is_empty(), "crates/{name}/src has no sources");
        for file in files {
            let text = std::fs::read_to_string(&file).expect("source file");
            for hit in impure_uses(&text) {
                found.push(format!("{}:{hit}", file.display()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "I/O or clocks in the pure core:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_checks_catch_what_they_look_for() {
    let layers: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let manifest = "[dependencies]\nserver = { workspace = true }\nserde = \"1\"\n\
                    [dev-dependencies]\nstudy = { workspace = true }\n";
    assert_eq!(workspace_deps(manifest, &layers), ["server"]);
    let code = "fn f() {}\nlet t = std::time::Instant::now(); // SystemTime in a comment\n";
    assert_eq!(
        impure_uses(code),
        ["2: std::time::Instant", "2: Instant::now"]
    );
}
