//! `coach export --to human-trials-csv`: a study's data directory and `coach play` logs as the
//! reference's raw human-trials CSV, read back by coach's reader, by `coach train-bc`, and (where the
//! Python reference is installed) by pandas and the reference's classes
//! (`tests/python/check_human_trials.py`).

use crate::common;

use common::{coach, export_human_trials, json_lines, ok, stderr};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    common::scratch("export_human", name)
}

/// Plays `agents` on cramped_room into `log`, then rewrites its header as a server would have
/// written it for people in the seats `people` names (`agents[i] = "human"`), with a tick and
/// `meta`, and stamps each step with a `wall_ms` (100 ms ticks from a `start` note at 1000 ms,
/// plus 1 to 3 ms of jitter).
fn study_log(log: &Path, agents: &str, seed: &str, people: &[usize], meta: Value) {
    ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        agents,
        "--horizon",
        "200",
        "--seed",
        seed,
        "--out",
        log.to_str().unwrap(),
    ]);
    let mut lines = json_lines(log);
    let header = &mut lines[0];
    for &i in people {
        header["agents"][i] = json!("human");
    }
    header["meta"]["tick_ms"] = json!(100);
    for (k, v) in meta.as_object().unwrap() {
        header["meta"][k] = v.clone();
    }
    let mut out = vec![lines[0].to_string()];
    out.push(
        json!({"type": "note", "t": 0, "kind": "start", "extra": {"wall_ms": 1000.0}}).to_string(),
    );
    for mut rec in lines.into_iter().skip(1) {
        if rec["type"] == "step" {
            let t = rec["t"].as_u64().unwrap();
            rec["extra"] = json!({"wall_ms": 1000 + 100 * (t + 1) + t % 3 + 1});
        }
        out.push(rec.to_string());
    }
    std::fs::write(log, out.join("\n") + "\n").unwrap();
}

/// A study directory: p1 plays seat 0 beside random6, p2 seat 1 beside greedy, and p3 and p4 share
/// one game (the same log linked into both directories).
fn study_dir(d: &Path) -> PathBuf {
    let data = d.join("data");
    for p in ["p1", "p2", "p3", "p4"] {
        std::fs::create_dir_all(data.join("participants").join(p)).unwrap();
    }
    let part = |p: &str, f: &str| data.join("participants").join(p).join(f);
    study_log(
        &part("p1", "eval.0.jsonl"),
        "greedy,random6",
        "1",
        &[0],
        json!({}),
    );
    study_log(
        &part("p2", "eval.0.jsonl"),
        "greedy,greedy",
        "2",
        &[1],
        json!({}),
    );
    let both = json!({"game_id": 7, "created_ms": 5, "participants": ["p3", "p4"]});
    study_log(
        &part("p3", "eval.0.jsonl"),
        "greedy,greedy",
        "3",
        &[0, 1],
        both,
    );
    std::fs::hard_link(part("p3", "eval.0.jsonl"), part("p4", "eval.0.jsonl")).unwrap();
    data
}

#[test]
fn a_study_exports_one_trial_per_game_with_people_and_robots_marked() {
    let d = scratch("study");
    let data = study_dir(&d);
    let games = export_human_trials(&data, &d.join("out.csv"));
    let summary: Vec<(&str, [bool; 2], [&str; 2], usize)> = games
        .iter()
        .map(|g| {
            let s = &g.steps[0];
            (
                g.trial_id.as_str(),
                s.player_is_human,
                [s.player_ids[0].as_str(), s.player_ids[1].as_str()],
                g.steps.len(),
            )
        })
        .collect();
    assert_eq!(
        summary,
        [
            (
                "participants/p1/eval.0",
                [true, false],
                ["p1", "random6"],
                200
            ),
            (
                "participants/p2/eval.0",
                [false, true],
                ["greedy", "p2"],
                200
            ),
            ("participants/p3/eval.0", [true, true], ["p3", "p4"], 200),
        ]
    );
    let log = json_lines(&data.join("participants/p1/eval.0.jsonl"));
    let g = &games[0];
    assert_eq!(g.layout_name, "cramped_room");
    let rows: Vec<String> = layouts::find("cramped_room", &[])
        .unwrap()
        .grid_string()
        .lines()
        .map(|r| format!("'{r}'"))
        .collect();
    assert_eq!(g.layout, format!("[{}]", rows.join(", ")));
    assert_eq!(g.steps[0].state, log[0]["start_state"]);
    let mut score = 0.0;
    for (t, s) in g.steps.iter().enumerate() {
        let step = &log[t + 2];
        // Row t holds s_t, the state the joint action was chosen in.
        if t > 0 {
            assert_eq!(s.state, log[t + 1]["state"], "row {t}");
        }
        let reward: f64 = step["sparse_r_by_agent"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_f64().unwrap())
            .sum();
        score += reward;
        assert_eq!(
            (s.reward, s.score, s.cur_gameloop),
            (reward, score, t as i64)
        );
        let elapsed = (100 * (t + 1) + t % 3 + 1) as f64 / 1000.0;
        assert_eq!(s.time_elapsed, elapsed, "row {t}");
        assert_eq!(s.time_left, (20.0 - elapsed).round(), "row {t}");
    }
    assert!(
        score > 0.0,
        "the game should score, to check the score column"
    );
}

#[test]
fn play_logs_export_as_robot_games_and_bad_logs_are_named() {
    let d = scratch("play");
    let logs = d.join("logs");
    ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        "greedy,random6",
        "--horizon",
        "60",
        "--episodes",
        "2",
        "--seed",
        "4",
        "--out",
        logs.to_str().unwrap(),
    ]);
    let games = export_human_trials(&logs, &d.join("out.csv"));
    let ids: Vec<(&str, [bool; 2], &str, f64)> = games
        .iter()
        .map(|g| {
            let s = &g.steps[0];
            (
                g.trial_id.as_str(),
                s.player_is_human,
                s.player_ids[1].as_str(),
                s.time_elapsed,
            )
        })
        .collect();
    // No clock in a bot run: times are ticks of the server's default 150 ms.
    assert_eq!(
        ids,
        [
            ("episode-0000", [false, false], "random6", 0.15),
            ("episode-0001", [false, false], "random6", 0.15),
        ]
    );
    assert_eq!(games[1].steps[59].time_left, 0.0);

    let bad = logs.join("episode-0001.jsonl");
    let text = std::fs::read_to_string(&bad).unwrap();
    std::fs::write(&bad, text.replacen("\"t\":5,", "\"t\":6,", 1)).unwrap();
    let out = coach(&[
        "export",
        "--to",
        "human-trials-csv",
        logs.to_str().unwrap(),
        d.join("bad.csv").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(
        e.contains("episode-0001.jsonl") && e.contains("does not replay"),
        "{e}"
    );
    assert!(!d.join("bad.csv").exists());
}

/// A step whose `extra.wall_ms` is not a number fails the export, naming the log and the field,
/// where it used to be read silently as a tick's time.
#[test]
fn a_step_whose_wall_clock_is_not_a_number_is_named() {
    let d = scratch("bad-wall");
    let logs = d.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let log = logs.join("game.jsonl");
    study_log(&log, "greedy,random6", "5", &[0], json!({}));
    let text = std::fs::read_to_string(&log).unwrap();
    // Step 3's clock: 1000 + 100 * 4 + 3 % 3 + 1.
    let bad = text.replacen("\"wall_ms\":1401", "\"wall_ms\":\"1401\"", 1);
    assert_ne!(bad, text, "step 3 has wall_ms 1401");
    std::fs::write(&log, bad).unwrap();
    let out = coach(&[
        "export",
        "--to",
        "human-trials-csv",
        logs.to_str().unwrap(),
        d.join("out.csv").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(e.contains("game.jsonl") && e.contains("wall_ms"), "{e}");
    assert!(!d.join("out.csv").exists());
}

#[test]
fn train_bc_reads_the_export_back_taking_the_people_s_steps() {
    let d = scratch("train");
    let data = study_dir(&d);
    let csv = d.join("out.csv");
    export_human_trials(&data, &csv);
    let out = coach(&[
        "train-bc",
        "--data",
        csv.to_str().unwrap(),
        "--layout",
        "cramped_room",
        "--max-epochs",
        "1",
        "--out",
        d.join("bc.onnx").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // p1's seat 0, p2's seat 1 and both seats of p3 and p4's game: 200 + 200 + 400.
    let e = stderr(&out);
    assert!(e.contains("3 games on cramped_room, 800 examples"), "{e}");
    assert!(d.join("bc.onnx").is_file());
}

#[test]
fn the_export_loads_and_replays_with_the_reference_s_readers() {
    let Some(py) = testdata::python(
        "pandas, overcooked_ai_py",
        "this test reads the export with pandas and the Python reference",
    ) else {
        return;
    };
    let d = scratch("python");
    let data = study_dir(&d);
    let logs = d.join("logs");
    ok(&[
        "play",
        "--layout",
        "coordination_ring",
        "--agents",
        "greedy,greedy",
        "--horizon",
        "300",
        "--episodes",
        "2",
        "--seed",
        "9",
        "--out",
        logs.to_str().unwrap(),
    ]);
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_human_trials.py");
    for (tag, dir) in [("study", &data), ("play", &logs)] {
        let csv = d.join(format!("{tag}.csv"));
        export_human_trials(dir, &csv);
        let out = std::process::Command::new(&py)
            .arg(&script)
            .arg(&csv)
            .output()
            .expect("python runs");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains("with no mismatch"),
            "{tag}: {stdout}\n{}",
            stderr(&out)
        );
    }
}
