//! The Python-literal parser on its own: values, escapes, locations, errors, and no panics on any input.

use kitchen::pyliteral::{parse, Loc, PyValue, Spanned};
use proptest::prelude::*;

fn v(text: &str) -> PyValue {
    parse(text).unwrap().value
}

#[test]
fn scalars() {
    assert_eq!(v("None"), PyValue::None);
    assert_eq!(v(" True "), PyValue::Bool(true));
    assert_eq!(v("-12"), PyValue::Int(-12));
    assert_eq!(v("-9223372036854775808"), PyValue::Int(i64::MIN));
    assert_eq!(v("- -3"), PyValue::Int(3));
    assert_eq!(v("+ 2.5"), PyValue::Float(2.5));
    assert_eq!(v("1_000"), PyValue::Int(1000));
    assert_eq!(v("2.5e1"), PyValue::Float(25.0));
    assert_eq!(v(".5"), PyValue::Float(0.5));
    assert_eq!(v("float('inf')"), PyValue::Float(f64::INFINITY));
    assert_eq!(v("-float(\"inf\")"), PyValue::Float(f64::NEG_INFINITY));
    assert_eq!(v("float('-Infinity')"), PyValue::Float(f64::NEG_INFINITY));
    assert!(matches!(v("float('nan')"), PyValue::Float(x) if x.is_nan()));
    assert_eq!(v("float(3)"), PyValue::Float(3.0));
}

#[test]
fn strings_and_escapes() {
    assert_eq!(
        v(r#"'a\'b\n\x41\u00e9\101'"#),
        PyValue::Str("a'b\nA\u{e9}A".into())
    );
    assert_eq!(v(r#""a" 'b'  """c"""  "#), PyValue::Str("abc".into()));
    assert_eq!(v("'''x\n'y'\n'''"), PyValue::Str("x\n'y'\n".into()));
    assert_eq!(v(r"r'\d'"), PyValue::Str("\\d".into()));
    assert_eq!(v(r"'\d'"), PyValue::Str("\\d".into()));
    assert_eq!(v("'a\\\nb'"), PyValue::Str("ab".into()));
}

#[test]
fn containers_keep_order_and_locations() {
    let s = parse("{ 'b': [1, 2,], # note\n 'a': (1,), 'c': (), 'd': (3) }").unwrap();
    let PyValue::Dict(pairs) = &s.value else {
        panic!()
    };
    let keys: Vec<_> = pairs.iter().map(|(k, _)| k.value.clone()).collect();
    assert_eq!(keys, ["b", "a", "c", "d"].map(|k| PyValue::Str(k.into())));
    assert_eq!(s.get("a").unwrap().loc, Loc { line: 2, col: 7 });
    assert!(matches!(&s.get("a").unwrap().value, PyValue::Tuple(t) if t.len() == 1));
    assert_eq!(s.get("c").unwrap().value, PyValue::Tuple(vec![]));
    assert_eq!(s.get("d").unwrap().value, PyValue::Int(3));
}

#[test]
fn string_char_locations() {
    let s = parse("{'g': \"\"\"ab\n   cd\"\"\"}").unwrap();
    let g = s.get("g").unwrap();
    assert_eq!(g.char_loc(0), Loc { line: 1, col: 10 });
    assert_eq!(g.char_loc(3), Loc { line: 2, col: 1 });
    assert_eq!(g.char_loc(6), Loc { line: 2, col: 4 });
}

#[test]
fn windows_line_ends_read_like_unix_ones() {
    let unix = parse("{'a': '''x\ny''',\n 'b': 1}").unwrap();
    let dos = parse("\u{feff}{'a': '''x\r\ny''',\r\n 'b': 1}").unwrap();
    assert_eq!(unix, dos);
    let loc = parse("{'a':\r 'b'}").unwrap().get("a").unwrap().loc;
    assert_eq!(loc, Loc { line: 2, col: 2 });
}

#[test]
fn last_duplicate_key_wins() {
    let s = parse("{'a': 1, 'a': 2}").unwrap();
    assert_eq!(s.get("a").unwrap().value, PyValue::Int(2));
    assert_eq!(s.to_json().unwrap(), serde_json::json!({"a": 2}));
}

#[test]
fn errors_say_where_and_what() {
    let cases = [
        ("{'a' 1}", "1:6: expected ':' after a dict key, found '1'"),
        ("[1 2]", "1:4: expected ',' or ']', found '2'"),
        ("\n  'abc", "2:3: unterminated string (no closing quote)"),
        (
            "'ab\ncd'",
            "1:4: unterminated string (line ended before the closing quote)",
        ),
        ("inf", "1:1: unknown name 'inf' (write float('inf'))"),
        ("foo", "1:1: unknown name 'foo'"),
        ("{}}", "1:3: expected end of input, found '}'"),
        ("", "1:1: expected a value, found end of input"),
        (
            "99999999999999999999",
            "1:1: integer 99999999999999999999 is too large",
        ),
        ("007", "1:1: leading zeros"),
        ("12abc", "1:3: unexpected 'a' in a number"),
        ("float('x')", "1:7: float() cannot read \"x\""),
        ("{[1]: 2}", "1:2: a list cannot be a dict key"),
        ("-'a'", "1:2: expected a number after the sign"),
        ("'\\x4'", "1:2: expected 2 hex digits"),
        ("@", "1:1: expected a value, found '@'"),
    ];
    for (text, want) in cases {
        let got = parse(text).unwrap_err().to_string();
        assert!(
            got.starts_with(want),
            "{text:?}: got {got:?}, want {want:?}"
        );
    }
    let deep = "[".repeat(1000);
    assert!(parse(&deep).unwrap_err().message.contains("nesting deeper"));
}

#[test]
fn json_conversion_rejects_inf() {
    let e = parse("{'x': [float('inf')]}")
        .unwrap()
        .to_json()
        .unwrap_err();
    assert_eq!(e.loc, Loc { line: 1, col: 8 });
    assert_eq!(
        parse("(1, 'a', None)").unwrap().to_json().unwrap(),
        serde_json::json!([1, "a", null])
    );
}

/// A value tree without locations, for round trips.
#[derive(Clone, Debug, PartialEq)]
enum Tree {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    List(Vec<Tree>),
    Tuple(Vec<Tree>),
    Dict(Vec<(String, Tree)>),
}

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![
        Just(Tree::None),
        any::<bool>().prop_map(Tree::Bool),
        prop_oneof![any::<i64>(), Just(i64::MIN), Just(i64::MAX)].prop_map(Tree::Int),
        prop_oneof![
            any::<f64>().prop_filter("finite", |x| x.is_finite()),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY)
        ]
        .prop_map(Tree::Float),
        "\\PC{0,12}|[\\\\'\"\n\t ]{0,6}".prop_map(Tree::Str),
    ];
    leaf.prop_recursive(4, 40, 5, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..5).prop_map(Tree::List),
            proptest::collection::vec(inner.clone(), 0..5).prop_map(Tree::Tuple),
            proptest::collection::vec(("[a-z_]{1,8}", inner), 0..5).prop_map(|kv| {
                // Unique keys, so the round trip is exact.
                let mut seen = std::collections::HashSet::new();
                Tree::Dict(
                    kv.into_iter()
                        .filter(|(k, _)| seen.insert(k.clone()))
                        .collect(),
                )
            }),
        ]
    })
}

/// Writes a tree as Python source, picking spellings from `style` (quotes, spacing, trailing commas).
fn write(t: &Tree, style: u32, out: &mut String) {
    let sep = if style & 1 == 0 {
        ", "
    } else {
        ",\n  # comment\n "
    };
    match t {
        Tree::None => out.push_str("None"),
        Tree::Bool(b) => out.push_str(if *b { "True" } else { "False" }),
        Tree::Int(i) => out.push_str(&i.to_string()),
        Tree::Float(x) if x.is_infinite() => out.push_str(if *x > 0.0 {
            "float('inf')"
        } else {
            "-float(\"inf\")"
        }),
        Tree::Float(x) => out.push_str(&format!("{x:e}")),
        Tree::Str(s) => {
            let q = if style & 2 == 0 { '\'' } else { '"' };
            out.push(q);
            for c in s.chars() {
                match c {
                    '\\' => out.push_str("\\\\"),
                    '\n' => out.push_str("\\n"),
                    '\t' => out.push_str(if style & 4 == 0 { "\\t" } else { "\\x09" }),
                    c if c == q => {
                        out.push('\\');
                        out.push(c);
                    }
                    c if (c as u32) < 0x20 || c == '\u{7f}' => {
                        out.push_str(&format!("\\u{:04x}", c as u32))
                    }
                    c => out.push(c),
                }
            }
            out.push(q);
        }
        Tree::List(items) | Tree::Tuple(items) => {
            let tuple = matches!(t, Tree::Tuple(_));
            out.push(if tuple { '(' } else { '[' });
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(sep);
                }
                write(item, style, out);
            }
            if (tuple && items.len() == 1) || (style & 8 != 0 && !items.is_empty()) {
                out.push(',');
            }
            out.push(if tuple { ')' } else { ']' });
        }
        Tree::Dict(pairs) => {
            out.push('{');
            for (i, (k, v)) in pairs.iter().enumerate() {
                if i > 0 {
                    out.push_str(sep);
                }
                write(&Tree::Str(k.clone()), style, out);
                out.push_str(": ");
                write(v, style, out);
            }
            out.push('}');
        }
    }
}

fn strip(s: &Spanned) -> Tree {
    match &s.value {
        PyValue::None => Tree::None,
        PyValue::Bool(b) => Tree::Bool(*b),
        PyValue::Int(i) => Tree::Int(*i),
        PyValue::Float(x) => Tree::Float(*x),
        PyValue::Str(s) => Tree::Str(s.clone()),
        PyValue::List(items) => Tree::List(items.iter().map(strip).collect()),
        PyValue::Tuple(items) => Tree::Tuple(items.iter().map(strip).collect()),
        PyValue::Dict(pairs) => Tree::Dict(
            pairs
                .iter()
                .map(|(k, v)| match &k.value {
                    PyValue::Str(s) => (s.clone(), strip(v)),
                    other => panic!("non-string key {other:?}"),
                })
                .collect(),
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn pyliteral_never_panics(s in "\\PC{0,80}") {
        let _ = parse(&s);
    }

    #[test]
    fn pyliteral_never_panics_on_near_python(s in "[\\[\\](){}:,'\"#\\\\ \\nuRr0-9.eE_+\\-TFNa-z]{0,60}") {
        if let Ok(v) = parse(&s) {
            let _ = v.to_json();
        }
    }

    #[test]
    fn written_values_parse_back(t in tree(), style in 0u32..16) {
        let mut text = String::new();
        write(&t, style, &mut text);
        let parsed = parse(&text);
        prop_assert!(parsed.is_ok(), "{}\n{:?}", text, parsed);
        prop_assert_eq!(strip(&parsed.unwrap()), t, "{}", text);
    }
}
