//! ARCHITECTURE.md's layering and pure-core invariants, checked against the workspace's own files.
//!
//! Layering: a crate's `[dependencies]` name only workspace crates on lower layers, and inside layer 0
//! only along the arrows `bots ─► encodings ─► planner ─► kitchen`. Pure core: the kitchen, planner,
//! encodings, bots, teacher, teaching and bc sources name no file, network, process, environment or
//! clock API. The Python package (`python/`) is a shell over kitchen, encodings, bots and layouts: it
//! adapts their types and copies none of their rules (it implements none of their traits and reads no
//! clock). A new crate fails the test until it is given a layer here and in ARCHITECTURE.md.
//!
//! Sources are read as Rust, not text: each file is parsed with `syn`, every `use` tree is flattened
//! into its paths (`use std::{fs, io}` is `std::fs` and `std::io`), and every path in the code, in
//! attributes and in macro arguments is checked, so comments and string literals never count.
//!
//! Builds without tract: the study file's parser (`study`, `teaching`) and its fuzz entry
//! (`fuzzing --features study_file`) resolve, by `cargo tree`, to no `tract` package, and their
//! sources name none of the learned partners' API (bots keeps it behind its `onnx` feature).

use proc_macro2::{Spacing, TokenStream, TokenTree};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use syn::visit::Visit;

/// Every workspace crate's layer, as ARCHITECTURE.md draws it (`e2e`, `loadkit`, `fuzzing` and
/// `testdata` are test support: `e2e` and `loadkit` sit beside the server they drive, so neither
/// uses it nor is used by it, `fuzzing` beside the cli as it feeds the parsers of every layer,
/// `testdata` at the bottom; `python` is a shell beside the cli).
const LAYERS: &[(&str, u8)] = &[
    ("kitchen", 0),
    ("planner", 0),
    ("encodings", 0),
    ("bots", 0),
    ("teacher", 0),
    ("policyfile", 0),
    ("modelcard", 0),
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
    ("loadkit", 3),
    ("cli", 4),
    ("python", 4),
    ("fuzzing", 4),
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

/// The workspace crates the Python package adapts; it depends on no other.
const PYTHON_ADAPTS: &[&str] = &["kitchen", "encodings", "bots", "layouts"];

/// The core's traits: implementing one in the Python package would be a rule (an agent, an
/// encoding, a timer) written outside the crate that owns it.
const CORE_TRAITS: &[&str] = &["Agent", "Resources", "Encoding", "Element", "DecisionTimer"];

/// The clock APIs the Python package must not read (its timing is the Python side's bench).
const CLOCKS: &[&str] = &["std::time::Instant", "Instant::now", "SystemTime", "tokio"];

/// The one Python-package file that may read a clock: `VectorKitchen`'s worker pool bounds how long
/// a worker spins before it parks; no state, reward or decision reads it.
const CLOCK_FOR_THE_POOL: &str = "pool.rs";

/// Every path a source names, with its line: each `use` tree flattened into its paths, every path
/// in code, types, patterns and attributes, and the `a::b` paths spelled in macro arguments.
#[derive(Default)]
struct Paths {
    /// `(line, segments)`; a glob import ends in `*`.
    found: Vec<(usize, Vec<String>)>,
    /// `(line, trait path)` of every `impl Trait for Type`.
    impls: Vec<(usize, Vec<String>)>,
}

impl Paths {
    /// Parses `code` as a Rust file and collects its paths.
    fn of(code: &str) -> Result<Paths, syn::Error> {
        let file = syn::parse_file(code)?;
        let mut paths = Paths::default();
        paths.visit_file(&file);
        Ok(paths)
    }

    fn use_tree(&mut self, prefix: &mut Vec<String>, tree: &syn::UseTree) {
        let (line, last) = match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                self.use_tree(prefix, &p.tree);
                prefix.pop();
                return;
            }
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    self.use_tree(prefix, t);
                }
                return;
            }
            syn::UseTree::Name(n) => (n.ident.span().start().line, n.ident.to_string()),
            syn::UseTree::Rename(r) => (r.ident.span().start().line, r.ident.to_string()),
            syn::UseTree::Glob(g) => (g.star_token.span.start().line, "*".to_string()),
        };
        let mut path = prefix.clone();
        if last != "self" {
            path.push(last);
        }
        self.found.push((line, path));
    }

    /// The `a::b::c` paths spelled in a macro's tokens (groups included).
    fn tokens(&mut self, tokens: TokenStream) {
        let mut path: Vec<String> = Vec::new();
        let mut line = 0;
        let mut colons = 0;
        fn flush(path: &mut Vec<String>, line: usize, found: &mut Vec<(usize, Vec<String>)>) {
            if path.len() > 1 {
                found.push((line, std::mem::take(path)));
            }
            path.clear();
        }
        for tree in tokens {
            match tree {
                TokenTree::Ident(ident) => {
                    if colons != 2 {
                        flush(&mut path, line, &mut self.found);
                    }
                    if path.is_empty() {
                        line = ident.span().start().line;
                    }
                    path.push(ident.to_string());
                    colons = 0;
                }
                TokenTree::Punct(p) if p.as_char() == ':' => {
                    colons = if colons == 1 || p.spacing() == Spacing::Joint {
                        colons + 1
                    } else {
                        3
                    };
                }
                TokenTree::Group(g) => {
                    flush(&mut path, line, &mut self.found);
                    colons = 0;
                    self.tokens(g.stream());
                }
                _ => {
                    flush(&mut path, line, &mut self.found);
                    colons = 0;
                }
            }
        }
        flush(&mut path, line, &mut self.found);
    }

    /// The lines that name one of `apis` (each an `a::b` path: it matches any path holding those
    /// segments in a row), as `line: api`.
    fn naming(&self, apis: &[&str]) -> Vec<String> {
        let mut hits = Vec::new();
        for (line, path) in &self.found {
            for api in apis {
                let want: Vec<&str> = api.split("::").collect();
                if path
                    .windows(want.len())
                    .any(|w| w.iter().zip(&want).all(|(a, b)| a == b))
                {
                    hits.push(format!("{line}: {api}"));
                }
            }
        }
        hits
    }
}

fn segments(path: &syn::Path) -> Vec<String> {
    path.segments.iter().map(|s| s.ident.to_string()).collect()
}

impl<'ast> Visit<'ast> for Paths {
    fn visit_item_use(&mut self, item: &'ast syn::ItemUse) {
        self.use_tree(&mut Vec::new(), &item.tree);
    }

    fn visit_item_extern_crate(&mut self, item: &'ast syn::ItemExternCrate) {
        let line = item.ident.span().start().line;
        self.found.push((line, vec![item.ident.to_string()]));
    }

    fn visit_path(&mut self, path: &'ast syn::Path) {
        if let Some(first) = path.segments.first() {
            self.found
                .push((first.ident.span().start().line, segments(path)));
        }
        syn::visit::visit_path(self, path);
    }

    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        self.tokens(mac.tokens.clone());
        syn::visit::visit_macro(self, mac);
    }

    fn visit_item_impl(&mut self, item: &'ast syn::ItemImpl) {
        if let Some((path, _)) = &item.trait_ {
            let line = item.impl_token.span.start().line;
            self.impls.push((line, segments(path)));
        }
        syn::visit::visit_item_impl(self, item);
    }
}

/// The lines of `code` that name an [`IMPURE`] API, as `line: api`; `Err` if it is not Rust.
fn impure_uses(code: &str) -> Result<Vec<String>, syn::Error> {
    Ok(Paths::of(code)?.naming(IMPURE))
}

/// Every source of `dir`, parsed, as (file, its paths); a file that does not parse fails the test.
fn parsed_sources(dir: &Path) -> Vec<(PathBuf, Paths)> {
    let mut files = Vec::new();
    sources(dir, &mut files);
    assert!(!files.is_empty(), "{} has no sources", dir.display());
    files
        .into_iter()
        .map(|file| {
            let text = std::fs::read_to_string(&file).expect("source file");
            let paths =
                Paths::of(&text).unwrap_or_else(|e| panic!("{}: not Rust: {e}", file.display()));
            (file, paths)
        })
        .collect()
}

#[test]
fn crates_use_only_lower_layers_and_layer_zero_follows_the_arrows() {
    let layers: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let mut broken = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(crates_dir())
        .expect("crates/")
        .map(|entry| entry.expect("crates/ entry").path())
        .collect();
    dirs.push(crates_dir().join("../python"));
    for dir in dirs {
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
        for (file, paths) in parsed_sources(&crates_dir().join(name).join("src")) {
            for hit in paths.naming(IMPURE) {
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
fn the_python_package_adapts_types_and_copies_no_rules() {
    let python = crates_dir().join("../python");
    let layers: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let manifest = std::fs::read_to_string(python.join("Cargo.toml")).expect("python/Cargo.toml");
    let deps = workspace_deps(&manifest, &layers);
    let mut found: Vec<String> = deps
        .iter()
        .filter(|d| !PYTHON_ADAPTS.contains(&d.as_str()))
        .map(|d| format!("python/Cargo.toml: depends on {d}, which it does not adapt"))
        .collect();
    for adapted in PYTHON_ADAPTS {
        if !deps.iter().any(|d| d == adapted) {
            found.push(format!("python/Cargo.toml: does not depend on {adapted}"));
        }
    }
    for (file, paths) in parsed_sources(&python.join("src")) {
        if !file.ends_with(CLOCK_FOR_THE_POOL) {
            for hit in paths.naming(CLOCKS) {
                found.push(format!("{}:{hit} (a clock)", file.display()));
            }
        }
        for (line, tr) in &paths.impls {
            if tr.last().is_some_and(|t| CORE_TRAITS.contains(&t.as_str())) {
                found.push(format!(
                    "{}:{line}: implements {} (a rule of the core)",
                    file.display(),
                    tr.join("::")
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "python/ copies rules:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_checks_catch_what_they_look_for() {
    let layers: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let manifest = "[dependencies]\nserver = { workspace = true }\nserde = \"1\"\n\
                    [dev-dependencies]\nstudy = { workspace = true }\n";
    assert_eq!(workspace_deps(manifest, &layers), ["server"]);
    let code =
        "fn f() {}\nfn g() { let t = std::time::Instant::now(); } // SystemTime in a comment\n";
    assert_eq!(
        impure_uses(code).unwrap(),
        ["2: std::time::Instant", "2: Instant::now"]
    );
}

#[test]
fn a_use_group_a_call_path_and_a_macro_argument_are_caught() {
    // A grouped `use`, which a text match for `std::fs` misses.
    assert_eq!(impure_uses("use std::{fs, io};\n").unwrap(), ["1: std::fs"]);
    assert_eq!(
        impure_uses("use std::{\n    io::Write,\n    time::{Duration, Instant as Clock},\n};\n")
            .unwrap(),
        ["3: std::time::Instant"]
    );
    assert_eq!(impure_uses("use std::fs::*;\n").unwrap(), ["1: std::fs"]);
    // A full path in a call, a type and a macro's arguments.
    let code = "fn f() -> Vec<u8> {\n    ::std::fs::read(\"x\").unwrap()\n}\n\
                fn g(_: std::net::TcpStream) {}\n\
                fn h() { println!(\"{:?}\", std::env::var(\"HOME\")); }\n\
                #[tokio::main]\nasync fn m() {}\n";
    assert_eq!(
        impure_uses(code).unwrap(),
        ["2: std::fs", "4: std::net", "5: std::env", "6: tokio"]
    );
    // Comments and strings are not code; a harmless `std::time` is not a clock.
    let clean = "// use std::fs;\n/// std::env::var\nfn f() -> &'static str { \"std::fs\" }\n\
                 use std::time::Duration;\nuse crate::tokio_like::Thing;\n";
    assert_eq!(impure_uses(clean).unwrap(), Vec::<String>::new());
    // What is not Rust is an error, never a pass.
    assert!(impure_uses("fn (").is_err());
}

#[test]
fn an_agent_written_in_the_adapter_is_caught() {
    let code =
        "impl bots::Agent for Mine {}\nimpl Clone for Mine { fn clone(&self) -> Self { *self } }\n";
    let paths = Paths::of(code).unwrap();
    let traits: Vec<_> = paths
        .impls
        .iter()
        .map(|(l, t)| (*l, t.join("::")))
        .collect();
    assert_eq!(
        traits,
        [(1, "bots::Agent".to_string()), (2, "Clone".to_string())]
    );
}

/// The builds that must hold no tract, as (package, features): the study file's parser (`study`,
/// and `teaching` under it) and its fuzz entry. `bots` keeps tract behind its `onnx` feature.
const WITHOUT_TRACT: &[(&str, &str)] =
    &[("study", ""), ("teaching", ""), ("fuzzing", "study_file")];

/// What the learned partners' code is named by: a source of a [`WITHOUT_TRACT`] crate naming one
/// would build only when another crate turns bots' `onnx` feature on.
const ONNX_API: &[&str] = &[
    "tract_onnx",
    "bots::onnx",
    "OnnxPolicy",
    "OnnxAgent",
    "Resources::policy",
];

/// The packages of `package`'s normal build (with `features`) as cargo resolves them, one
/// `name vX.Y.Z` a line.
fn cargo_tree(package: &str, features: &str) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let manifest = crates_dir().join("../Cargo.toml");
    let mut cmd = std::process::Command::new(cargo);
    cmd.args([
        "tree",
        "--offline",
        "-e",
        "normal",
        "--prefix",
        "none",
        "-p",
        package,
    ])
    .arg("--manifest-path")
    .arg(&manifest);
    if !features.is_empty() {
        cmd.args(["--features", features]);
    }
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("running cargo tree -p {package}: {e}"));
    assert!(
        out.status.success(),
        "cargo tree -p {package} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("cargo tree prints UTF-8")
}

fn tract_packages(tree: &str) -> Vec<&str> {
    let mut found: Vec<&str> = tree.lines().filter(|l| l.starts_with("tract")).collect();
    found.sort();
    found.dedup();
    found
}

#[test]
fn the_study_file_parser_and_its_fuzzer_build_without_tract() {
    // The check can fail: the robots with their default features hold tract.
    assert!(
        !tract_packages(&cargo_tree("bots", "")).is_empty(),
        "bots with its default features should hold tract (the onnx feature)"
    );
    let mut found = Vec::new();
    for (package, features) in WITHOUT_TRACT {
        let tree = cargo_tree(package, features);
        assert!(
            tree.lines().any(|l| l.starts_with("bots v")),
            "{package} no longer uses bots: this check says nothing (update it)"
        );
        for p in tract_packages(&tree) {
            found.push(format!("{package} (features {features:?}) builds {p}"));
        }
        let dir = crates_dir().join(package).join("src");
        for (file, paths) in parsed_sources(&dir) {
            for hit in paths.naming(ONNX_API) {
                found.push(format!("{}:{hit}", file.display()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "the learned partners (tract) in the study file's parser:\n{}",
        found.join("\n")
    );
    // And the source check catches a policy named in a `use` group.
    let code = "use bots::{Agent, OnnxPolicy};\n";
    assert_eq!(Paths::of(code).unwrap().naming(ONNX_API), ["1: OnnxPolicy"]);
}
