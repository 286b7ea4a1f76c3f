//! Comparing JSON values in tests, with the place of the first difference.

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
