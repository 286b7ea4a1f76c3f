//! `coach export --to overcooked-ai`: the reference's trajectory JSON, checked structurally here and,
//! where the Python reference is installed, by replaying it in the reference itself
//! (`tests/python/check_export.py`).

use crate::common;

use common::{coach, ok, play_greedy, stderr};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("export", name)
}

/// Plays and exports one game; returns the trajectory path.
fn play_and_export(dir: &Path, tag: &str, play: &[&str]) -> PathBuf {
    let log = dir.join(format!("{tag}.jsonl"));
    let traj = dir.join(format!("{tag}.json"));
    let mut args = vec!["play", "--out", log.to_str().unwrap()];
    args.extend(play);
    ok(&args);
    ok(&[
        "export",
        "--to",
        "overcooked-ai",
        log.to_str().unwrap(),
        traj.to_str().unwrap(),
    ]);
    traj
}

#[test]
fn the_trajectory_has_the_reference_keys_and_shapes() {
    let d = scratch("shape");
    let traj = play_and_export(
        &d,
        "g",
        &[
            "--layout",
            "cramped_room",
            "--agents",
            "greedy,greedy",
            "--horizon",
            "150",
            "--state-every",
            "40",
        ],
    );
    let t: Value = serde_json::from_str(&std::fs::read_to_string(&traj).unwrap()).unwrap();
    let n = 150;
    assert_eq!(
        t["ep_states"][0].as_array().unwrap().len(),
        n,
        "s_0..s_{{T-1}} even with state_every 40"
    );
    assert_eq!(t["ep_actions"][0].as_array().unwrap().len(), n);
    assert_eq!(t["ep_lengths"], serde_json::json!([n]));
    let dones = t["ep_dones"][0].as_array().unwrap();
    assert!(dones[..n - 1].iter().all(|d| d == false) && dones[n - 1] == true);
    let rewards: f64 = t["ep_rewards"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .sum();
    assert_eq!(t["ep_returns"][0].as_f64().unwrap(), rewards);
    assert!(rewards > 0.0, "greedy bots score in 150 steps");
    assert_eq!(t["ep_states"][0][0]["timestep"], 0);
    assert_eq!(t["ep_states"][0][n - 1]["timestep"], n - 1);
    assert_eq!(t["mdp_params"][0]["layout_name"], "cramped_room");
    assert_eq!(
        t["mdp_params"][0]["terrain"][0],
        serde_json::json!(["X", "X", "P", "X", "X"])
    );
    assert_eq!(
        t["mdp_params"][0]["start_player_positions"],
        serde_json::json!([[1, 2], [3, 1]])
    );
    assert_eq!(
        t["env_params"][0],
        serde_json::json!({"start_state_fn": null, "horizon": 150, "info_level": 0, "num_mdp": 1})
    );
}

#[test]
fn a_divergent_log_is_not_exported() {
    let d = scratch("divergent");
    let log = d.join("g.jsonl");
    play_greedy(&log, 30, &[]);
    let text = std::fs::read_to_string(&log).unwrap();
    let edited = text.replacen("\"timestep\":5", "\"timestep\":6", 1);
    assert_ne!(edited, text);
    std::fs::write(&log, edited).unwrap();
    let out_path = d.join("g.json");
    let out = coach(&[
        "export",
        "--to",
        "overcooked-ai",
        log.to_str().unwrap(),
        out_path.to_str().unwrap(),
    ]);
    let err = stderr(&out);
    assert!(
        !out.status.success()
            && err.contains("does not replay")
            && err.contains("step 4: state.timestep"),
        "{err}"
    );
    assert!(!out_path.exists());
}

/// The interpreter with overcooked_ai_py (1.1.0) importable, or None (skip) outside CI.
fn reference_python() -> Option<String> {
    testdata::python(
        "overcooked_ai_py",
        "this test replays exports in the Python reference",
    )
}

#[test]
fn exports_replay_in_the_python_reference_without_a_mismatch() {
    let Some(py) = reference_python() else { return };
    let d = scratch("python");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_export.py");
    let games: [(&str, &[&str]); 3] = [
        (
            "greedy",
            &[
                "--layout",
                "cramped_room",
                "--agents",
                "greedy,greedy",
                "--horizon",
                "400",
                "--seed",
                "2",
            ],
        ),
        (
            "mixed",
            &[
                "--layout",
                "coordination_ring",
                "--agents",
                "random6,greedy",
                "--horizon",
                "400",
                "--seed",
                "3",
                "--state-every",
                "7",
            ],
        ),
        (
            "asym",
            &[
                "--layout",
                "asymmetric_advantages",
                "--agents",
                "greedy,random6",
                "--horizon",
                "300",
                "--seed",
                "5",
            ],
        ),
    ];
    for (tag, args) in games {
        let traj = play_and_export(&d, tag, args);
        let out = Command::new(&py)
            .arg(&script)
            .arg(&traj)
            .output()
            .expect("python runs");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains("with no mismatch"),
            "{tag}: reference replay failed:\n{stdout}\n{}",
            stderr(&out)
        );
    }
    // The check itself catches a wrong reward.
    let traj = d.join("greedy.json");
    let mut t: Value = serde_json::from_str(&std::fs::read_to_string(&traj).unwrap()).unwrap();
    let r = &mut t["ep_rewards"][0];
    let i = r
        .as_array()
        .unwrap()
        .iter()
        .position(|x| x != 0)
        .expect("a delivery");
    let lost = r[i].as_f64().unwrap();
    r[i] = Value::from(0);
    let ret = t["ep_returns"][0].as_f64().unwrap() - lost;
    t["ep_returns"][0] = Value::from(ret as i64);
    let bad = d.join("bad.json");
    std::fs::write(&bad, t.to_string()).unwrap();
    let out = Command::new(&py).arg(&script).arg(&bad).output().unwrap();
    let err = stderr(&out);
    assert!(
        !out.status.success() && err.contains(&format!("step {i}: reward")),
        "{err}"
    );
}
