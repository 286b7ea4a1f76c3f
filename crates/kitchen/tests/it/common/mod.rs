//! Shared test helpers: reference data paths and building kitchens from the reference layout files.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;

use kitchen::{Kitchen, Layout};

/// `../shared/reference/overcooked_ai/<rel>`, or None (skip) outside CI.
pub fn oracle_path(rel: &str) -> Option<PathBuf> {
    testdata::reference(&format!("overcooked_ai/{rel}"))
}

/// A layout from `.layout` text via `Layout::parse`, with the dynamics flag set directly (so that
/// `Kitchen::new`'s own old-dynamics check is what gets tested).
pub fn layout_from_text(name: &str, text: &str, old_dynamics: bool) -> Layout {
    let mut layout =
        Layout::parse(&format!("test:{name}"), name, text).unwrap_or_else(|e| panic!("{e}"));
    layout.old_dynamics = old_dynamics;
    layout
}

/// The kitchen for a reference layout file, or None when the reference data is absent.
pub fn reference_kitchen(name: &str, old_dynamics: bool) -> Option<Kitchen> {
    let path = oracle_path(&format!("layouts/{name}.layout"))?;
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Some(Kitchen::new(layout_from_text(name, &text, old_dynamics)).expect("kitchen builds"))
}

pub use testdata::json_diff;
