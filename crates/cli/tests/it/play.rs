//! `coach play`: logs that replay, byte-identical reruns, plans, state_every, argument errors.

use crate::common;

use common::{coach, json_lines, ok, play_greedy, stderr};
use std::path::{Path, PathBuf};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("play", name)
}

/// Plans for cramped_room: player 1 fills and starts the pot, player 0 fetches a dish, serves at step 39.
fn write_plans(dir: &Path) -> (String, String) {
    let (n, s, e, w, x, i) = (
        "[0,-1]",
        "[0,1]",
        "[1,0]",
        "[-1,0]",
        "[0,0]",
        "\"interact\"",
    );
    let mut p0 = vec![s, i, e];
    p0.extend([x; 14]);
    p0.push(n);
    p0.extend([x; 17]);
    p0.extend([i, s, e, s, i]);
    let p1 = [e, i, w, n, i, e, i, w, n, i, e, i, w, n, i, i, e];
    let a = dir.join("p0.json");
    let b = dir.join("p1.json");
    std::fs::write(&a, format!("[{}]", p0.join(","))).unwrap();
    std::fs::write(&b, format!("[{}]", p1.join(","))).unwrap();
    (
        format!("plan:{}", a.display()),
        format!("plan:{}", b.display()),
    )
}

#[test]
fn fixed_plans_deliver_a_soup_and_the_log_replays() {
    let d = scratch("plans");
    let (a, b) = write_plans(&d);
    let log = d.join("game.jsonl");
    let agents = format!("{a},{b}");
    let out = ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        &agents,
        "--horizon",
        "60",
        "--seed",
        "1",
        "--out",
        log.to_str().unwrap(),
    ]);
    assert!(
        out.contains("score 20, soups 1, shaped by agent [5, 9]"),
        "{out}"
    );
    let replay = ok(&["replay", log.to_str().unwrap()]);
    assert!(
        replay.contains("60 steps replayed, 60 states checked, score 20, soups 1"),
        "{replay}"
    );
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(text.lines().count(), 62, "header + 60 steps + end");
    assert!(text.lines().nth(40).unwrap().contains("\"soup_delivery\""));
}

#[test]
fn the_same_arguments_give_byte_identical_logs() {
    let d = scratch("rerun");
    let run = |sub: &str| {
        let out = d.join(sub);
        let stdout = ok(&[
            "play",
            "--layout",
            "cramped_room",
            "--agents",
            "greedy,random6",
            "--horizon",
            "150",
            "--episodes",
            "3",
            "--seed",
            "9",
            "--threads",
            "2",
            "--out",
            out.to_str().unwrap(),
        ]);
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        files.sort();
        // The summaries name the output directory; blank out exactly that path, so the two runs compare
        // equal wherever the repository is checked out.
        (stdout.replace(out.to_str().unwrap(), "OUT"), files)
    };
    let (out1, files1) = run("one");
    let (out2, files2) = run("two");
    let names: Vec<&str> = files1.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "episode-0000.jsonl",
            "episode-0001.jsonl",
            "episode-0002.jsonl"
        ]
    );
    assert_eq!(files1, files2, "logs differ between identical runs");
    assert_eq!(out1, out2);
    // Summaries come in episode order, whatever thread finished first.
    let order: Vec<&str> = out1.lines().map(|l| l.split(':').next().unwrap()).collect();
    assert_eq!(order, ["episode 0", "episode 1", "episode 2"]);
    // Different episodes are different games.
    assert_ne!(files1[0].1, files1[1].1);
    for (name, _) in &files1 {
        ok(&["replay", d.join("one").join(name).to_str().unwrap()]);
    }
}

#[test]
fn state_every_k_thins_the_states_and_still_replays() {
    let d = scratch("state_every");
    let log = d.join("g.jsonl");
    play_greedy(&log, 100, &["--state-every", "30"]);
    let with_state: Vec<u64> = json_lines(&log)
        .into_iter()
        .filter(|v| v["type"] == "step" && v.get("state").is_some())
        .map(|v| v["t"].as_u64().unwrap())
        .collect();
    assert_eq!(with_state, [29, 59, 89, 99]);
    let replay = ok(&["replay", log.to_str().unwrap()]);
    assert!(
        replay.contains("100 steps replayed, 4 states checked"),
        "{replay}"
    );
}

#[test]
fn old_dynamics_are_recorded_and_replayed() {
    let d = scratch("old");
    let log = d.join("g.jsonl");
    play_greedy(&log, 120, &["--old-dynamics"]);
    let header = std::fs::read_to_string(&log).unwrap();
    assert!(header
        .lines()
        .next()
        .unwrap()
        .contains("\"dynamics\":\"old\""));
    ok(&["replay", log.to_str().unwrap()]);
}

#[test]
fn bad_arguments_are_named() {
    let d = scratch("bad");
    let log = d.join("g.jsonl");
    let log = log.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--agents", "greedy"],
            "1 agents (greedy), but layout cramped_room has 2 players",
        ),
        (vec!["--agents", "greedy,chef"], "unknown agent"),
        (
            vec!["--agents", "greedy,plan:/nonexistent/plan.json"],
            "reading plan file /nonexistent/plan.json",
        ),
        (
            vec!["--agents", "greedy,greedy", "--state-every", "0"],
            "state-every",
        ),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["play", "--layout", "cramped_room", "--out", log];
        args.extend(extra);
        let out = coach(&args);
        assert!(!out.status.success(), "{args:?} should fail");
        let err = stderr(&out);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let plan = d.join("bad_plan.json");
    std::fs::write(&plan, r#"[[0,1],"jump"]"#).unwrap();
    let agents = format!("greedy,plan:{}", plan.display());
    let out = coach(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        &agents,
        "--out",
        log,
    ]);
    let err = stderr(&out);
    assert!(!out.status.success() && err.contains("entry 1"), "{err}");
}
