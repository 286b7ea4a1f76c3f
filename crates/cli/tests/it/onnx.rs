//! ONNX robots through the built binary: `coach policy example` writes policies, `coach play` plays
//! them byte-identically for the same seed, `coach bench bots` reports their decision latency, a
//! study naming them checks, and bad files are refused before anything starts, naming the file.

use crate::common;

use common::{coach, ok, scratch, stderr};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const DEFAULT_STUDY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../study/default-study.toml");

fn example(dir: &Path, kind: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(format!("{kind}.onnx"));
    let mut args = vec![
        "policy",
        "example",
        "--kind",
        kind,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let text = ok(&args);
    assert!(text.contains("wrote"), "{text}");
    out
}

fn play(agents: &str, log: &Path, seed: &str) -> String {
    ok(&[
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        agents,
        "--horizon",
        "120",
        "--seed",
        seed,
        "--out",
        log.to_str().unwrap(),
    ])
}

#[test]
fn onnx_robots_play_byte_identically_for_the_same_seed_and_replay() {
    let d = scratch("onnx", "play");
    let mlp = example(&d, "mlp", &[]);
    let conv = example(&d, "conv", &["--layout", "cramped_room", "--filters", "4"]);
    for agents in [
        format!("onnx:{},greedy", mlp.display()),
        format!("greedy,onnx:{}?sample=argmax&unstick=true", conv.display()),
        format!("onnx:{}?temp=0.5,onnx:{}", mlp.display(), conv.display()),
    ] {
        let (a, b, c) = (d.join("a.jsonl"), d.join("b.jsonl"), d.join("c.jsonl"));
        play(&agents, &a, "7");
        play(&agents, &b, "7");
        play(&agents, &c, "8");
        let (a_bytes, b_bytes) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert_eq!(a_bytes, b_bytes, "{agents}: same seed, different logs");
        assert_ne!(
            a_bytes,
            std::fs::read(&c).unwrap(),
            "{agents}: seed ignored"
        );
        let text = String::from_utf8(a_bytes).unwrap();
        assert!(
            text.contains("onnx:"),
            "the header names the agents: {agents}"
        );
        ok(&["replay", a.to_str().unwrap(), "--require-complete"]);
    }
    // The same weights seed writes the same file.
    let again = d.join("again");
    std::fs::create_dir_all(&again).unwrap();
    assert_eq!(
        std::fs::read(&mlp).unwrap(),
        std::fs::read(example(&again, "mlp", &[])).unwrap()
    );
}

#[test]
fn bad_policy_files_and_options_are_refused_before_playing() {
    let d = scratch("onnx", "bad");
    let text = d.join("notes.onnx");
    std::fs::write(&text, "just some text\n").unwrap();
    let conv = example(&d, "conv", &["--layout", "cramped_room"]);
    let mlp = example(&d, "mlp", &[]);
    let cases = [
        (
            format!("onnx:{},greedy", text.display()),
            "not an ONNX model",
            "notes.onnx",
        ),
        (
            format!("onnx:{},greedy", d.join("missing.onnx").display()),
            "missing.onnx",
            "reading",
        ),
        // A conv policy for cramped_room (5×4) on a 7×5 layout.
        (
            format!("onnx:{},greedy", conv.display()),
            "grid but layout",
            "conv.onnx",
        ),
        (
            format!("onnx:{}?temp=zero,greedy", mlp.display()),
            "temp=zero",
            "not a number",
        ),
    ];
    for (i, (agents, a, b)) in cases.iter().enumerate() {
        let log = d.join(format!("{i}.jsonl"));
        let layout = if i == 2 {
            "asymmetric_advantages"
        } else {
            "cramped_room"
        };
        let out = coach(&[
            "play",
            "--layout",
            layout,
            "--agents",
            agents,
            "--out",
            log.to_str().unwrap(),
        ]);
        let err = stderr(&out);
        assert!(!out.status.success(), "{agents} was accepted");
        assert!(err.contains(a) && err.contains(b), "{agents}: {err}");
        assert!(!log.exists(), "{agents}: a log was started");
    }
}

#[test]
fn bench_bots_reports_decision_latency_of_an_onnx_robot() {
    let d = scratch("onnx", "bench");
    let mlp = example(&d, "mlp", &[]);
    let agents = format!("onnx:{},greedy", mlp.display());
    let out = ok(&[
        "bench", "bots", "--agents", &agents, "--steps", "800", "--builds", "3", "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let lat = v["decision_latency"].as_array().unwrap();
    assert_eq!(lat.len(), 2, "{v}");
    assert_eq!(lat[0]["calls"], 800);
    let (p50, p99) = (
        lat[0]["p50_us"].as_f64().unwrap(),
        lat[0]["p99_us"].as_f64().unwrap(),
    );
    assert!(p50 > 0.0 && p99 >= p50, "{v}");
}

fn study_with(dir: &Path, partner: &str, assist: &str) -> PathBuf {
    let text = std::fs::read_to_string(DEFAULT_STUDY).unwrap();
    let text = text.replace("partner = \"greedy\"", &format!("partner = {partner:?}"));
    let text = text.replace(
        "teacher = \"fully-assistive\"",
        &format!("teacher = \"fully-assistive\"\nassist_robot = {assist:?}"),
    );
    assert!(text.contains(partner) && text.contains(assist));
    let file = dir.join("study.toml");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn a_study_with_onnx_robots_checks_and_a_bad_file_is_refused_at_start() {
    let d = scratch("onnx", "study");
    let mlp = example(&d, "mlp", &[]);
    let good = format!("onnx:{}?sample=argmax", mlp.display());
    let file = study_with(&d, &good, &format!("onnx:{}", mlp.display()));
    let out = ok(&["study", "check", file.to_str().unwrap()]);
    assert!(out.contains(": ok: study"), "{out}");

    let bad = d.join("bad.onnx");
    std::fs::write(&bad, [0x08u8, 0x07, 0x12, 0x00]).unwrap();
    let bad_name = format!("onnx:{}", bad.display());
    let file = study_with(&d, "greedy", &bad_name);
    let out = coach(&["study", "check", file.to_str().unwrap()]);
    let err = stderr(&out);
    assert!(!out.status.success());
    assert!(
        err.contains("assist_robot") && err.contains("bad.onnx"),
        "{err}"
    );
    assert!(err.contains("not an ONNX model"), "{err}");

    // `coach serve` refuses the same file at start-up instead of serving.
    let file = study_with(&d, &bad_name, "greedy");
    let data = d.join("data");
    let mut child = Command::new(env!("CARGO_BIN_EXE_coach"))
        .args([
            "serve",
            "--study",
            file.to_str().unwrap(),
            "--addr",
            "127.0.0.1:0",
        ])
        .arg("--data")
        .arg(&data)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("coach serve started with a bad policy file");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(!status.success());
    assert!(
        err.contains("evaluation.partner") && err.contains("bad.onnx"),
        "{err}"
    );
}

/// `coach play`'s per-episode scores, from its summary lines.
fn play_scores(stdout: &str) -> Vec<f64> {
    stdout
        .lines()
        .map(|l| {
            let score = l.split("score ").nth(1).expect("a summary line");
            score.split(',').next().unwrap().parse().expect("a number")
        })
        .collect()
}

#[test]
fn crossplay_cells_are_coach_play_games_and_the_chart_is_written() {
    let d = scratch("onnx", "crossplay");
    let models = d.join("models");
    std::fs::create_dir_all(&models).unwrap();
    let bc =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/bc_cramped_room_human2019.onnx");
    for name in ["ppo_sp", "ppo_bc"] {
        std::fs::copy(&bc, models.join(format!("{name}_cramped_room.onnx"))).unwrap();
    }
    std::fs::copy(&bc, models.join("bc_cramped_room_human2019.onnx")).unwrap();
    // H differs from the others, so the seat orders are different games.
    example(&models, "mlp", &["--seed", "7"]);
    std::fs::rename(
        models.join("mlp.onnx"),
        models.join("bc_cramped_room_human2019_test.onnx"),
    )
    .unwrap();
    let out = d.join("out");
    let (m, o) = (models.to_str().unwrap(), out.to_str().unwrap());
    let common = ["--episodes", "4", "--horizon", "250", "--seed", "5"];
    let mut args = vec![
        "crossplay",
        "--models",
        m,
        "--layouts",
        "cramped_room",
        "--out",
        o,
    ];
    args.extend(common);
    let md = ok(&args);
    assert!(
        md.contains("| cramped_room |") && md.contains("verdict"),
        "{md}"
    );
    let table: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("crossplay.json")).unwrap()).unwrap();
    let cells = table["cells"].as_array().unwrap();
    assert_eq!(
        cells.len(),
        7,
        "SP+SP and three pairings in both seat orders"
    );
    // SP+SP (the BC model with itself, old dynamics) and H+SP, replayed with `coach play`.
    for cell in [&cells[0], &cells[2]] {
        let agents: Vec<&str> = cell["agents"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_str().unwrap())
            .collect();
        let joined = agents.join(",");
        let dir = d.join("play");
        let mut play = vec![
            "play",
            "--layout",
            "cramped_room",
            "--old-dynamics",
            "--agents",
            &joined,
            "--out",
            dir.to_str().unwrap(),
        ];
        play.extend(common);
        let scores = play_scores(&ok(&play));
        let cross: Vec<f64> = cell["scores"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(cross, scores, "{}", cell["pairing"]);
        let mean = scores.iter().sum::<f64>() / 4.0;
        assert_eq!(cell["stats"]["mean"].as_f64().unwrap(), mean);
    }
    assert!(
        play_scores_nonzero(cells),
        "the BC pair scores something, so the comparison means something"
    );
    let csv = std::fs::read_to_string(out.join("crossplay.csv")).unwrap();
    assert_eq!(csv.lines().count(), 8, "{csv}");
    let svg = std::fs::read_to_string(out.join("crossplay.svg")).unwrap();
    assert!(svg.contains(">PPO_BC+H</text>") && svg.contains(">cramped_room</text>"));
    assert!(std::fs::read(out.join("crossplay.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));

    // A missing model is named before anything plays or is written.
    std::fs::remove_file(models.join("ppo_bc_cramped_room.onnx")).unwrap();
    let out2 = d.join("out2");
    let r = coach(&[
        "crossplay",
        "--models",
        m,
        "--layouts",
        "cramped_room",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    let err = stderr(&r);
    assert!(
        err.contains("ppo_bc_cramped_room.onnx") && err.contains("does not exist"),
        "{err}"
    );
    assert!(!out2.exists());
}

fn play_scores_nonzero(cells: &[serde_json::Value]) -> bool {
    cells[0]["scores"]
        .as_array()
        .unwrap()
        .iter()
        .any(|x| x.as_f64().unwrap() > 0.0)
}
