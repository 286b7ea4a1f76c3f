//! `json::number_to_json`, the one place coach spells a number in JSON: non-finite values travel as the
//! strings `"inf"`, `"-inf"` and `"nan"` (never `null`), whole values as integers, and all read back.

use kitchen::json::{number_from_json, number_to_json};
use serde_json::{json, Value};

#[test]
fn non_finite_numbers_are_strings_never_null() {
    assert_eq!(number_to_json(f64::INFINITY), json!("inf"));
    assert_eq!(number_to_json(f64::NEG_INFINITY), json!("-inf"));
    assert_eq!(number_to_json(f64::NAN), json!("nan"));
    for x in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        assert_ne!(number_to_json(x), Value::Null);
    }
}

#[test]
fn whole_values_are_integers_and_everything_reads_back() {
    assert_eq!(number_to_json(20.0).to_string(), "20");
    assert_eq!(number_to_json(-3.0).to_string(), "-3");
    assert_eq!(number_to_json(0.5).to_string(), "0.5");
    // 2^53 and beyond stay floats: an integer there could not round-trip every value.
    assert_eq!(
        number_to_json(9_007_199_254_740_992.0).to_string(),
        "9007199254740992.0"
    );
    for x in [
        0.0,
        20.0,
        -3.0,
        0.5,
        1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        assert_eq!(number_from_json(&number_to_json(x)), Some(x), "{x}");
    }
    assert!(number_from_json(&number_to_json(f64::NAN))
        .unwrap()
        .is_nan());
    assert_eq!(number_from_json(&json!("infinity")), None);
    assert_eq!(number_from_json(&Value::Null), None);
}
