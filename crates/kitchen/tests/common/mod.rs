//! Shared test helpers: reference data paths and building kitchens from the reference layout files.
#![allow(dead_code)]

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

/// The first place two JSON values differ, as `path: expected X, got Y` (object key order included).
pub fn json_diff(
    path: &str,
    expected: &serde_json::Value,
    actual: &serde_json::Value,
) -> Option<String> {
    use serde_json::Value;
    match (expected, actual) {
        (Value::Object(a), Value::Object(b)) => {
            let ka: Vec<&String> = a.keys().collect();
            let kb: Vec<&String> = b.keys().collect();
            if ka != kb {
                return Some(format!("{path}: expected keys {ka:?}, got {kb:?}"));
            }
            a.iter()
                .find_map(|(k, va)| json_diff(&format!("{path}.{k}"), va, &b[k]))
        }
        (Value::Array(a), Value::Array(b)) => {
            if let Some(d) = a
                .iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| json_diff(&format!("{path}[{i}]"), x, y))
            {
                return Some(d);
            }
            (a.len() != b.len()).then(|| {
                format!(
                    "{path}: expected {} elements, got {}: expected {expected}, got {actual}",
                    a.len(),
                    b.len()
                )
            })
        }
        (Value::Number(x), Value::Number(y)) => (x.as_f64() != y.as_f64()
            || x.is_f64() != y.is_f64())
        .then(|| format!("{path}: expected {x}, got {y}")),
        _ => (expected != actual).then(|| format!("{path}: expected {expected}, got {actual}")),
    }
}
