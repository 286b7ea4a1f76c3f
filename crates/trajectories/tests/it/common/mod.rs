//! Shared test helpers: the reference's layout files as kitchens.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;

use kitchen::{Kitchen, Layout};

pub use testdata::json_diff;

/// `../shared/reference/overcooked_ai/<rel>`, or None (skip) outside CI.
pub fn oracle_path(rel: &str) -> Option<PathBuf> {
    testdata::reference(&format!("overcooked_ai/{rel}"))
}

/// The kitchen for a reference layout file with the dynamics flag set, or None when the reference
/// data is absent.
pub fn reference_kitchen(name: &str, old_dynamics: bool) -> Option<Kitchen> {
    let path = oracle_path(&format!("layouts/{name}.layout"))?;
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut layout =
        Layout::parse(&format!("test:{name}"), name, &text).unwrap_or_else(|e| panic!("{e}"));
    layout.old_dynamics = old_dynamics;
    Some(Kitchen::new(layout).expect("kitchen builds"))
}
