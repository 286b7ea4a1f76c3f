//! `coach encode` end to end: the document it writes (shape, nesting, number spelling), errors that name
//! the file, state and field, and, with the Python reference, the very document the reference's
//! `.tolist()` gives for the same states (`tests/python/encode_reference.py json`).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{coach, scratch, stderr};
use serde_json::Value;

fn encode(args: &[&str]) -> Value {
    let o = coach(args);
    assert!(o.status.success(), "coach {args:?} failed: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("stdout is one JSON object")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const START: &str = r#"{"players": [{"position": [1, 2], "orientation": [0, -1], "held_object": null},
    {"position": [3, 1], "orientation": [0, -1], "held_object": null}], "objects": [],
    "bonus_orders": [], "all_orders": [], "timestep": 0}"#;

#[test]
fn writes_numpy_nesting_with_ints_for_lossless_and_floats_for_featurized() {
    let d = scratch("encode", "nesting");
    let states = write(&d, "states.json", &format!("[{START}, {START}]"));
    let s = states.to_str().unwrap();
    let v = encode(&[
        "encode",
        "--layout",
        "cramped_room",
        "--states",
        s,
        "--kind",
        "lossless",
    ]);
    assert_eq!(v["kind"], "lossless");
    assert_eq!(v["shape"], serde_json::json!([5, 4, 26]));
    let e = v["encodings"].as_array().unwrap();
    assert_eq!(e.len(), 2);
    assert_eq!(e[0].as_array().unwrap().len(), 2);
    // [player][x][y][channel]: player 0 stands at (1, 2).
    assert_eq!(e[0][0][1][2][0], Value::from(1));
    assert!(e[0][0][1][2][0].is_u64(), "lossless values are integers");
    assert_eq!(e[0][0].as_array().unwrap().len(), 5);
    assert_eq!(e[0][0][0].as_array().unwrap().len(), 4);
    assert_eq!(e[0][0][0][0].as_array().unwrap().len(), 26);

    let out = d.join("f.json");
    let o = coach(&[
        "encode",
        "--layout",
        "cramped_room",
        "--states",
        s,
        "--kind",
        "featurized",
        "--num-pots",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["shape"], serde_json::json!([76]));
    assert_eq!(v["encodings"][1][1].as_array().unwrap().len(), 76);
    assert!(
        v["encodings"][0][0][0].is_f64(),
        "featurized values are floats"
    );
}

#[test]
fn errors_name_the_file_the_state_and_the_field() {
    let d = scratch("encode", "errors");
    let bad = START.replace(
        "[3, 1], \"orientation\": [0, -1]",
        "[3, 1], \"orientation\": [0, 7]",
    );
    let states = write(&d, "bad.json", &format!("[{START}, {bad}]"));
    let o = coach(&[
        "encode",
        "--layout",
        "cramped_room",
        "--states",
        states.to_str().unwrap(),
        "--kind",
        "featurized",
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("bad.json"), "{err}");
    assert!(err.contains("state 1"), "{err}");
    assert!(err.contains("players[1].orientation"), "{err}");

    let off = START.replace("[3, 1]", "[0, 0]");
    let states = write(&d, "off.json", &format!("[{off}]"));
    let o = coach(&[
        "encode",
        "--layout",
        "cramped_room",
        "--states",
        states.to_str().unwrap(),
        "--kind",
        "lossless",
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("off.json") && err.contains("state 0"), "{err}");
    assert!(err.contains("players[1].position"), "{err}");

    let states = write(&d, "notarray.json", "{}");
    let o = coach(&[
        "encode",
        "--layout",
        "cramped_room",
        "--states",
        states.to_str().unwrap(),
        "--kind",
        "lossless",
    ]);
    assert!(
        stderr(&o).contains("expected a JSON array"),
        "{}",
        stderr(&o)
    );
}

/// The interpreter with overcooked_ai_py importable, or None (skip) outside CI.
fn reference_python() -> Option<String> {
    testdata::python(
        "overcooked_ai_py",
        "this test compares `coach encode` with the Python reference",
    )
}

#[test]
fn the_document_equals_the_references_tolist_on_oracle_states() {
    let Some(oracle) = testdata::reference("overcooked_ai/oracle") else {
        return;
    };
    let Some(py) = reference_python() else { return };
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/encode_reference.py");
    let d = scratch("encode", "reference");
    let mut compared = 0;
    for (file, layout, old) in [
        (
            "coordination_ring__new__greedy.json",
            "coordination_ring",
            false,
        ),
        (
            "forced_coordination__old__greedy.json",
            "forced_coordination",
            true,
        ),
        ("cramped_room__old__mixed.json", "cramped_room", true),
    ] {
        let text = std::fs::read_to_string(oracle.join(file)).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        let states: Vec<Value> = v["states"]
            .as_array()
            .unwrap()
            .iter()
            .step_by(25)
            .cloned()
            .collect();
        assert!(states.len() >= 10, "{file}: {} states", states.len());
        let path = d.join(format!("{layout}.json"));
        std::fs::write(&path, serde_json::to_vec(&states).unwrap()).unwrap();
        for (kind, extra) in [
            ("lossless", ["--horizon", "380"]),
            ("featurized", ["--num-pots", "2"]),
        ] {
            let mut args = vec![
                "encode",
                "--layout",
                layout,
                "--states",
                path.to_str().unwrap(),
                "--kind",
                kind,
            ];
            args.extend(extra);
            let mut ref_args = vec![script.to_str().unwrap(), "json"];
            ref_args.extend(&args[1..]);
            if old {
                args.push("--old-dynamics");
                ref_args.push("--old-dynamics");
            }
            let ours = encode(&args);
            let o = Command::new(&py).args(&ref_args).output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let theirs: Value = serde_json::from_slice(&o.stdout).unwrap();
            // serde_json keeps 1 and 1.0 apart, so this also checks int versus float spelling.
            assert!(
                ours == theirs,
                "{layout} {kind}: coach encode differs from the reference"
            );
            compared += states.len();
        }
    }
    assert!(compared >= 60, "only {compared} encodings compared");
}
