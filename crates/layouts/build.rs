//! Embeds every `*.layout` file of the repository's top-level `layouts/` directory.
//!
//! Generating the `include_str!` list here (instead of writing it by hand) means a new layout file is
//! picked up by dropping it into `layouts/`; cargo reruns this script when that directory changes.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../layouts");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            let stem = path
                .file_name()?
                .to_str()?
                .strip_suffix(".layout")?
                .to_string();
            Some(stem)
        })
        .collect();
    names.sort();
    let mut code = String::from("/// Every embedded layout as (name, text), sorted by name.\npub static EMBEDDED: &[(&str, &str)] = &[\n");
    for name in &names {
        assert!(
            !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
            "layout file name {name:?} must use only letters, digits and '_'"
        );
        let path = dir.join(format!("{name}.layout"));
        println!("cargo:rerun-if-changed={}", path.display());
        writeln!(
            code,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("embedded.rs");
    std::fs::write(&out, code).unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
}
