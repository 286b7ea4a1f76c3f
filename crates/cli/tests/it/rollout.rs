//! `coach rollout` end to end: the built binary replays oracle actions exactly, and bad layouts,
//! actions and start states fail with a message naming what and where.

use crate::common;

use std::collections::BTreeSet;
use std::path::PathBuf;

use common::{coach, stderr};
use serde_json::{json, Value};

/// A scratch file unique to this test process and `tag`.
fn scratch(tag: &str, contents: &str) -> PathBuf {
    let path =
        std::env::temp_dir().join(format!("coach-rollout-test-{}-{tag}", std::process::id()));
    std::fs::write(&path, contents).unwrap();
    path
}

/// Runs a rollout that must succeed and returns its JSON.
fn rollout_ok(args: &[&str]) -> Value {
    let o = coach(args);
    assert!(o.status.success(), "coach {args:?} failed: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("stdout is one JSON object")
}

/// Runs a rollout that must fail and returns its error text.
fn rollout_err(args: &[&str]) -> String {
    let o = coach(args);
    assert!(!o.status.success(), "coach {args:?} should fail");
    assert!(o.stdout.is_empty(), "nothing on stdout on failure");
    stderr(&o)
}

#[test]
fn oracle_actions_replay_to_the_oracle_states_rewards_and_events() {
    let Some(dir) = testdata::reference("overcooked_ai") else {
        return;
    };
    for (file, layout, old) in [
        ("cramped_room__new__mixed.json", "cramped_room", false),
        (
            "asymmetric_advantages__old__greedy.json",
            "asymmetric_advantages",
            true,
        ),
    ] {
        let d: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("oracle").join(file)).unwrap())
                .unwrap();
        let actions = scratch(&format!("oracle-{layout}"), &d["actions"].to_string());
        let layout_path = dir.join("layouts").join(format!("{layout}.layout"));
        let mut args = vec![
            "rollout",
            "--layout",
            layout_path.to_str().unwrap(),
            "--actions",
            actions.to_str().unwrap(),
        ];
        if old {
            args.push("--old-dynamics");
        }
        let out = rollout_ok(&args);
        assert_eq!(out["states"], d["states"], "{file}: states");
        for key in ["sparse_r_by_agent", "shaped_r_by_agent"] {
            assert_eq!(out[key], d[key], "{file}: {key}");
        }
        let as_sets = |v: &Value| -> Vec<BTreeSet<String>> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|step| {
                    step.as_array()
                        .unwrap()
                        .iter()
                        .map(|e| e.to_string())
                        .collect()
                })
                .collect()
        };
        assert_eq!(
            as_sets(&out["events"]),
            as_sets(&d["events"]),
            "{file}: events"
        );
    }
}

#[test]
fn builtin_layout_start_state_and_out_file() {
    let actions = scratch(
        "small",
        r#"[[[0, -1], "interact"], [[-1, 0], [0, 0]], ["interact", [1, 0]]]"#,
    );
    let out = rollout_ok(&[
        "rollout",
        "--layout",
        "cramped_room",
        "--actions",
        actions.to_str().unwrap(),
    ]);
    let states = out["states"].as_array().unwrap();
    assert_eq!(states.len(), 4);
    assert_eq!(states[0]["timestep"], 0);
    assert_eq!(states[3]["timestep"], 3);
    // Player 2 faces the empty counter above it: its interact does nothing. Player 1 walks up,
    // turns west to the onion dispenser and takes an onion.
    assert_eq!(states[1]["players"][1]["held_object"], Value::Null);
    assert_eq!(
        states[3]["players"][0]["held_object"],
        json!({"name": "onion", "position": [1, 1]})
    );
    assert_eq!(out["sparse_r_by_agent"], json!([[0, 0], [0, 0], [0, 0]]));
    assert_eq!(
        out["events"],
        json!([[], [], [["onion_pickup", 0], ["useful_onion_pickup", 0]]])
    );

    // Starting from a given state, writing to a file.
    let mut start = states[2].clone();
    start["timestep"] = json!(7);
    let start_file = scratch("start", &start.to_string());
    let out_file = std::env::temp_dir().join(format!(
        "coach-rollout-test-{}-out.json",
        std::process::id()
    ));
    let o = coach(&[
        "rollout",
        "--layout",
        "cramped_room",
        "--start-state",
        start_file.to_str().unwrap(),
        "--actions",
        actions.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
    assert_eq!(written["states"][0], start);
    assert_eq!(written["states"][3]["timestep"], 10);
}

#[test]
fn bad_input_fails_naming_the_step_and_problem() {
    let good = scratch("good", r#"[[[0, 0], [0, 0]]]"#);
    let good = good.to_str().unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--actions".into(), scratch("jump", r#"[[[0,0],[0,0]], [[0,0],"jump"]]"#).display().to_string()],
         "actions[1][1]: unknown action \"jump\""),
        (vec!["--actions".into(), scratch("three", r#"[[[0,0],[0,0],[0,0]]]"#).display().to_string()],
         "actions[0]: 3 actions for 2 players"),
        (vec!["--actions".into(), scratch("diag", r#"[[[1,1],[0,0]]]"#).display().to_string()],
         "actions[0][0]: unknown action [1,1]"),
        (vec!["--actions".into(), scratch("notjson", "[[[0,0],").display().to_string()], "is not valid JSON"),
        (vec!["--actions".into(), scratch("object", "{}").display().to_string()], "expected a JSON array of joint actions"),
        (vec!["--actions".into(), "/nonexistent/actions.json".into()], "cannot read actions file /nonexistent/actions.json"),
        (vec!["--actions".into(), good.into(), "--start-state".into(),
              scratch("badstart", r#"{"players": [{"position": [0, 0], "orientation": [0, -1], "held_object": null}, {"position": [3, 1], "orientation": [0, -1], "held_object": null}], "objects": []}"#).display().to_string()],
         "players[0].position: (0, 0) is Counter, not floor"),
        (vec!["--actions".into(), good.into(), "--start-state".into(), scratch("onep", r#"{"players": [], "objects": []}"#).display().to_string()],
         "players: layout cramped_room has 2 players, the state has 0"),
    ];
    for (extra, want) in cases {
        let mut args: Vec<&str> = vec!["rollout", "--layout", "cramped_room"];
        args.extend(extra.iter().map(String::as_str));
        let err = rollout_err(&args);
        assert!(
            err.contains(want),
            "coach {args:?}: expected {want:?} in {err:?}"
        );
    }
    // Layout problems.
    let err = rollout_err(&["rollout", "--layout", "no_such_layout", "--actions", good]);
    assert!(err.contains("no layout named 'no_such_layout'"), "{err}");
    let broken = std::env::temp_dir().join(format!(
        "coach-rollout-test-{}-broken.layout",
        std::process::id()
    ));
    std::fs::write(&broken, "{'grid': '''XXPXX\nO 1 X\nXDXSX'''").unwrap();
    let err = rollout_err(&[
        "rollout",
        "--layout",
        broken.to_str().unwrap(),
        "--actions",
        good,
    ]);
    assert!(
        err.contains("broken.layout"),
        "the error names the file: {err}"
    );
    let ragged = std::env::temp_dir().join(format!(
        "coach-rollout-test-{}-ragged.layout",
        std::process::id()
    ));
    std::fs::write(&ragged, "{'grid': '''XXPXX\nO 1 XX\nXDXSX'''}").unwrap();
    let err = rollout_err(&[
        "rollout",
        "--layout",
        ragged.to_str().unwrap(),
        "--actions",
        good,
    ]);
    assert!(
        err.contains("ragged.layout"),
        "the error names the file: {err}"
    );
}

#[test]
fn old_dynamics_need_three_ingredient_orders() {
    let Some(dir) = testdata::reference("overcooked_ai/layouts") else {
        return;
    };
    let good = scratch("good-old", r#"[[[0, 0], [0, 0]]]"#);
    let mdp_test = dir.join("mdp_test.layout");
    let err = rollout_err(&[
        "rollout",
        "--layout",
        mdp_test.to_str().unwrap(),
        "--old-dynamics",
        "--actions",
        good.to_str().unwrap(),
    ]);
    assert!(err.contains("3 ingredients"), "{err}");
}

#[test]
fn an_unreadable_layout_prints_its_path_and_its_cause_once() {
    let missing = std::env::temp_dir()
        .join(format!("coach-rollout-test-{}-none", std::process::id()))
        .join("gone.layout");
    let path = missing.to_str().unwrap();
    let actions = scratch("unreadable-layout", "[]");
    let err = rollout_err(&[
        "rollout",
        "--layout",
        path,
        "--actions",
        actions.to_str().unwrap(),
    ]);
    // The whole message: the layouts crate's context, then the OS error, once each.
    let cause = std::fs::read_to_string(&missing).unwrap_err();
    assert_eq!(
        err.trim_end(),
        format!("error: cannot read layout file {path}: {cause}")
    );
}
