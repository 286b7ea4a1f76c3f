//! `coach train-bc` end to end: from `coach play` logs, a study-style data directory and the real
//! human-trials CSV to ONNX bytes, and the errors for data it must refuse.

use crate::common;

use common::{coach, ok, play_greedy, scratch, stderr};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    scratch("train_bc", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `coach train-bc` with a few epochs; returns the output.
fn train(data: &[&Path], extra: &[&str], out: &Path) -> std::process::Output {
    let mut args = vec!["train-bc", "--data"];
    args.extend(data.iter().map(|p| s(p)));
    args.extend(["--out", s(out)]);
    if !extra.contains(&"--max-epochs") {
        args.extend(["--max-epochs", "3"]);
    }
    args.extend(extra);
    coach(&args)
}

/// `coach train-bc` on one human-trials CSV, for cramped_room under the old dynamics (the 2019 data).
fn train_on_cramped_room(csv: &Path, epochs: &str, out: &Path) -> std::process::Output {
    let extra = [
        "--layout",
        "cramped_room",
        "--old-dynamics",
        "--max-epochs",
        epochs,
    ];
    train(&[csv], &extra, out)
}

#[test]
fn play_logs_train_a_policy_and_the_same_seed_gives_the_same_bytes() {
    let d = dir("play");
    let logs = d.join("logs");
    ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        "greedy,greedy",
        "--horizon",
        "100",
        "--episodes",
        "3",
        "--seed",
        "5",
        "--out",
        s(&logs),
    ]);
    let (a, b, c) = (d.join("a.onnx"), d.join("b.onnx"), d.join("c.onnx"));
    let args = ["--layout", "cramped_room", "--seed", "9"];
    let out = train(&[&logs], &args, &a);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    // 3 games x 100 steps x 2 players.
    assert!(text.starts_with("600 examples of 96 features"), "{text}");
    assert_eq!(text.matches("train loss").count(), 3, "{text}");
    assert!(text.contains("val loss"), "{text}");
    assert!(stderr(&out).contains("3 session logs, 600 examples (0 logs of other layouts skipped)"));
    let out = train(&[&logs], &args, &b);
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&a).unwrap();
    assert!(bytes.len() > 4 * (96 * 64 + 64 * 64 + 64 * 6));
    assert_eq!(
        bytes,
        std::fs::read(&b).unwrap(),
        "same data and seed, same bytes"
    );
    let out = train(&[&logs], &["--layout", "cramped_room", "--seed", "10"], &c);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_ne!(bytes, std::fs::read(&c).unwrap());
    // --test-data reports accuracy on held-out games and leaves the training alone.
    let held_out = d.join("held-out.jsonl");
    play_greedy(&held_out, 50, &["--seed", "77"]);
    let out = train(
        &[&logs],
        &[
            "--layout",
            "cramped_room",
            "--seed",
            "9",
            "--test-data",
            s(&held_out),
        ],
        &c,
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let line = text
        .lines()
        .find(|l| l.starts_with("test accuracy "))
        .expect(&text);
    let acc: f64 = line.split(' ').nth(2).unwrap().parse().unwrap();
    assert!(
        (0.0..=1.0).contains(&acc) && line.ends_with("on 100 held-out examples"),
        "{line}"
    );
    assert_eq!(
        text.lines()
            .filter(|l| l.starts_with("epoch"))
            .collect::<Vec<_>>(),
        String::from_utf8(train(&[&logs], &args, &b).stdout)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("epoch"))
            .collect::<Vec<_>>(),
        "held-out games do not change training"
    );
    // --players picks the indices that give examples.
    let out = train(
        &[&logs],
        &["--layout", "cramped_room", "--players", "1"],
        &c,
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert!(text.starts_with("300 examples"), "{text}");
    let out = train(
        &[&logs],
        &["--layout", "cramped_room", "--players", "2"],
        &c,
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("--players 2: the layout has 2 players"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_study_directory_gives_the_human_players_steps() {
    let d = dir("study");
    let p = d.join("data/participants/p-1");
    std::fs::create_dir_all(&p).unwrap();
    // A coach play log whose header says player 1 was the human, as the server writes it.
    let log = d.join("g.jsonl");
    play_greedy(&log, 80, &[]);
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut header: Value = serde_json::from_str(&lines[0]).unwrap();
    header["agents"] = serde_json::json!(["greedy", "human"]);
    lines[0] = header.to_string();
    std::fs::write(p.join("training-1.0.jsonl"), lines.join("\n") + "\n").unwrap();
    std::fs::write(d.join("data/assignments.jsonl"), "").unwrap();
    // The study's games on another layout are skipped, not refused.
    ok(&[
        "play",
        "--layout",
        "asymmetric_advantages",
        "--agents",
        "greedy,greedy",
        "--horizon",
        "20",
        "--out",
        s(&p.join("tutorial.0.jsonl")),
    ]);
    let out = train(
        &[&d.join("data")],
        &["--layout", "cramped_room"],
        &d.join("m.onnx"),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("1 session logs, 80 examples (1 logs of other layouts skipped)"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn logs_of_another_layout_or_dynamics_are_refused() {
    let d = dir("refuse");
    let log = d.join("aa.jsonl");
    ok(&[
        "play",
        "--layout",
        "asymmetric_advantages",
        "--agents",
        "greedy,greedy",
        "--horizon",
        "20",
        "--out",
        s(&log),
    ]);
    let out = train(&[&log], &["--layout", "cramped_room"], &d.join("m.onnx"));
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("aa.jsonl: the game was played on layout \"asymmetric_advantages\", not on --layout \"cramped_room\""),
        "{err}"
    );
    let log = d.join("cr.jsonl");
    play_greedy(&log, 20, &[]);
    let out = train(
        &[&log],
        &["--layout", "cramped_room", "--old-dynamics"],
        &d.join("m.onnx"),
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("played under the new dynamics"),
        "{}",
        stderr(&out)
    );
    assert!(!d.join("m.onnx").exists());
}

/// A one-game human-trials CSV on cramped_room from a played log's start state, with `action` as
/// the second row's joint action.
fn csv_with_action(d: &Path, action: &str) -> PathBuf {
    let log = d.join("start.jsonl");
    play_greedy(&log, 1, &[]);
    let text = std::fs::read_to_string(&log).unwrap();
    let header: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let state = header["start_state"].to_string().replace('"', "\"\"");
    let grid = "\"['XXPXX', 'O  2O', 'X1  X', 'XDXSX']\"";
    let mut csv = String::from(
        "state,joint_action,reward,score,layout,layout_name,trial_id,player_0_is_human,player_1_is_human\n",
    );
    for ja in ["[[0, 0], [0, 0]]", action] {
        csv.push_str(&format!(
            "\"{state}\",\"{ja}\",0,0,{grid},cramped_room,7,True,False\n"
        ));
    }
    let path = d.join("trials.csv");
    std::fs::write(&path, csv).unwrap();
    path
}

#[test]
fn a_csv_row_with_a_bad_action_names_the_file_row_and_field() {
    let d = dir("badcsv");
    let path = csv_with_action(&d, "[[0, 0], 'JUMP']");
    let out = train(&[&path], &["--layout", "cramped_room"], &d.join("m.onnx"));
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("trials.csv: row 3, column joint_action[1]: unknown action \"JUMP\""),
        "{err}"
    );
    // The same file with a good action trains on the human player only (player 0).
    let path = csv_with_action(&d, "[[0, 0], 'INTERACT']");
    let out = train(&[&path], &["--layout", "cramped_room"], &d.join("m.onnx"));
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert!(!out.status.success(), "2 examples are too few to split");
    assert!(
        stderr(&out).contains("1 games on cramped_room, 2 examples"),
        "{}",
        stderr(&out)
    );
    assert!(stderr(&out).contains("too few"), "{} {text}", stderr(&out));
}

#[test]
fn the_real_2019_trials_train_on_cramped_room_under_the_old_dynamics() {
    let Some(csv) = testdata::reference("human/dummy_2019_hh_trials.csv") else {
        return;
    };
    let d = dir("real");
    let out = train_on_cramped_room(&csv, "2", &d.join("m.onnx"));
    assert!(out.status.success(), "{}", stderr(&out));
    // Trial 110: 1143 rows, both players human.
    assert!(
        stderr(&out)
            .contains("1 games on cramped_room, 2286 examples (2 games on other layouts skipped)"),
        "{}",
        stderr(&out)
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(text.matches("train loss").count(), 2, "{text}");
}

/// The interpreter with pandas and the overcooked-ai wheel's human data, or None (skip) outside CI.
fn pandas_python() -> Option<(String, PathBuf)> {
    testdata::python_probe(
        "import pandas, os, overcooked_ai_py as o; print(os.path.join(os.path.dirname(o.__file__), 'data', 'human_data'))",
        "this test converts the 2019 human data shipped in the overcooked-ai wheel",
    )
    .map(|(py, dir)| (py, PathBuf::from(dir)))
}

#[test]
fn the_full_2019_training_data_converts_and_every_game_replays_under_the_old_dynamics() {
    use trajectories::{
        check_human_layout, episode_from_human_game, human_trials_from_csv, reference_layout_name,
    };
    let Some((py, data_dir)) = pandas_python() else {
        return;
    };
    let d = dir("pickle");
    let csv = d.join("train.csv");
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/human_pickle_to_csv.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .arg(data_dir.join("clean_train_trials.pickle"))
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let games = human_trials_from_csv(&std::fs::read_to_string(&csv).unwrap()).unwrap();
    assert_eq!(games.len(), 39);
    let mut rows = 0;
    for game in &games {
        let name = reference_layout_name(&game.layout_name);
        let layout = layouts::find(name, &[])
            .unwrap()
            .with_old_dynamics(true)
            .unwrap();
        let k = kitchen::Kitchen::new(layout).unwrap();
        check_human_layout(&k, game).unwrap();
        let ep = episode_from_human_game(&k, game).unwrap();
        let canonical = |s: &kitchen::State| {
            let mut c = s.clone();
            c.objects.sort_by_key(|o| (o.pos.y, o.pos.x));
            c
        };
        let mut s = ep.states[0].clone();
        let mut info = kitchen::StepInfo::default();
        for t in 0..ep.actions.len() {
            assert_eq!(
                canonical(&s),
                canonical(&ep.states[t]),
                "trial {} step {t}",
                game.trial_id
            );
            k.step(&mut s, &ep.actions[t], &mut info);
        }
        rows += ep.actions.len();
    }
    assert_eq!(rows, 46_729);
    // And train-bc reads it: the 8 cramped_room games, both players.
    let out = train_on_cramped_room(&csv, "1", &d.join("m.onnx"));
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("8 games on cramped_room"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn the_shipped_human_model_plays_in_coach() {
    let model =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/bc_cramped_room_human2019.onnx");
    let d = dir("shipped");
    let agents = format!("onnx:{}?unstick=true,greedy", model.display());
    let text = ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--old-dynamics",
        "--agents",
        &agents,
        "--horizon",
        "60",
        "--seed",
        "3",
        "--out",
        s(&d.join("g.jsonl")),
    ]);
    assert!(text.contains("score"), "{text}");
    ok(&["replay", s(&d.join("g.jsonl"))]);
}

#[test]
fn several_layouts_train_one_model_and_a_layout_without_games_is_named() {
    let d = dir("several");
    let logs = |layout: &str| {
        let out = d.join(layout);
        ok(&[
            "play",
            "--layout",
            layout,
            "--agents",
            "greedy,greedy",
            "--horizon",
            "50",
            "--episodes",
            "2",
            "--seed",
            "3",
            "--out",
            s(&out),
        ]);
        out
    };
    let (a, b) = (logs("cramped_room"), logs("asymmetric_advantages"));
    let m = d.join("m.onnx");
    let out = train(
        &[&a, &b],
        &[
            "--layout",
            "cramped_room",
            "--layout",
            "asymmetric_advantages",
        ],
        &m,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    // 2 layouts x 2 games x 50 steps x 2 players.
    assert!(text.starts_with("400 examples of 96 features"), "{text}");
    let err = stderr(&out);
    // Each layout's reader reads both directories: its own games, and the other's skipped.
    for line in [
        "2 session logs, 200 examples (0 logs of other layouts skipped)",
        "0 session logs, 0 examples (2 logs of other layouts skipped)",
    ] {
        assert_eq!(err.matches(line).count(), 2, "{err}");
    }
    // The model plays on a layout it never saw.
    let game = d.join("ring.jsonl");
    ok(&[
        "play",
        "--layout",
        "coordination_ring",
        "--agents",
        &format!("onnx:{},greedy", m.display()),
        "--horizon",
        "20",
        "--out",
        s(&game),
    ]);
    assert!(game.is_file());
    // A comma list is the same as repeating the flag; a layout with no games is an error naming it.
    let out = train(
        &[&a, &b],
        &["--layout", "cramped_room,coordination_ring"],
        &d.join("n.onnx"),
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("none of the data was played on layout coordination_ring"),
        "{}",
        stderr(&out)
    );
    assert!(!d.join("n.onnx").exists());
}
