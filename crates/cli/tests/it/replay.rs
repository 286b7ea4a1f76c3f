//! `coach replay`: exit 0 on a faithful log, exit 1 naming the first divergent step and field.

use crate::common;

use common::{coach, json_lines, ok, play_greedy};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("replay", name)
}

/// A 200-step greedy game on cramped_room (it delivers soups), as JSON lines.
fn game(dir: &Path) -> (PathBuf, Vec<Value>) {
    let log = dir.join("game.jsonl");
    play_greedy(&log, 200, &["--seed", "4"]);
    let lines = json_lines(&log);
    (log, lines)
}

fn write(path: &Path, lines: &[Value]) {
    std::fs::write(
        path,
        lines.iter().map(|v| format!("{v}\n")).collect::<String>(),
    )
    .unwrap();
}

/// Runs replay on `lines` and returns (success, stdout, stderr).
fn replay(dir: &Path, lines: &[Value], extra: &[&str]) -> (bool, String, String) {
    let p = dir.join("edited.jsonl");
    write(&p, lines);
    let mut args = vec!["replay", p.to_str().unwrap()];
    args.extend(extra);
    let out = coach(&args);
    let s = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.success(), s(&out.stdout), s(&out.stderr))
}

fn step(lines: &[Value], t: u64) -> usize {
    lines
        .iter()
        .position(|v| v["type"] == "step" && v["t"] == t)
        .unwrap()
}

#[test]
fn a_played_log_replays_cleanly() {
    let d = scratch("clean");
    let (log, lines) = game(&d);
    let stdout = ok(&["replay", log.to_str().unwrap(), "--require-complete"]);
    assert!(
        stdout.contains("200 steps replayed, 200 states checked"),
        "{stdout}"
    );
    assert!(stdout.contains("complete (ended: horizon)"), "{stdout}");
    let end = lines.last().unwrap();
    assert!(
        end["soups"].as_u64().unwrap() > 0,
        "greedy bots deliver in 200 steps"
    );
    let score = format!("score {}", end["sparse_total"]);
    assert!(stdout.contains(&score), "{stdout}");
}

#[test]
fn hand_edits_fail_with_the_step_and_field() {
    let d = scratch("edits");
    let (_, base) = game(&d);
    // A delivery step, so a reward edit changes a real non-zero value.
    let t_deliver = base
        .iter()
        .find(|v| {
            v["type"] == "step"
                && v["sparse_r_by_agent"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|r| r != 0)
        })
        .map(|v| v["t"].as_u64().unwrap())
        .unwrap();
    let who = (0..2)
        .find(|k| base[step(&base, t_deliver)]["sparse_r_by_agent"][*k] != 0)
        .unwrap();
    type Edit = Box<dyn Fn(&mut Vec<Value>)>;
    let cases: Vec<(Edit, String)> = vec![
        (
            Box::new(|v| {
                let i = step(v, 17);
                v[i]["sparse_r_by_agent"][0] = json!(20)
            }),
            "step 17: sparse_r_by_agent[0]: log has 20, replay gives 0".into(),
        ),
        (
            Box::new(move |v| {
                let i = step(v, t_deliver);
                v[i]["sparse_r_by_agent"][who] = json!(0)
            }),
            format!("step {t_deliver}: sparse_r_by_agent[{who}]: log has 0, replay gives 20"),
        ),
        (
            Box::new(|v| {
                let i = step(v, 50);
                v[i]["state"]["timestep"] = json!(7)
            }),
            "step 50: state.timestep: log has 7, replay gives 51".into(),
        ),
        (
            Box::new(|v| {
                let i = step(v, 60);
                v.remove(i);
            }),
            "step 60: t: log has 61, expected 60".into(),
        ),
        (
            Box::new(|v| {
                let n = v.len() - 1;
                v[n]["shaped_by_agent"][1] = json!(-1)
            }),
            "end record: shaped_by_agent[1]: log has -1".into(),
        ),
    ];
    for (edit, want) in cases {
        let mut v = base.clone();
        edit(&mut v);
        let (ok, _, err) = replay(&d, &v, &[]);
        assert!(!ok, "edit caught: {want}");
        assert!(err.contains(&want), "want {want:?}, got {err}");
    }
    // An edited action shows up at its own step: take a step where player 0 moved and make its
    // action an interact, which never moves anyone.
    let moved = |t: u64| {
        let before = if t == 0 {
            &base[0]["start_state"]
        } else {
            &base[step(&base, t - 1)]["state"]
        };
        before["players"][0]["position"] != base[step(&base, t)]["state"]["players"][0]["position"]
    };
    let t = (0..200).find(|t| moved(*t)).unwrap();
    let mut v = base.clone();
    let i = step(&v, t);
    v[i]["joint_action"][0] = json!("interact");
    let (ok, _, err) = replay(&d, &v, &[]);
    assert!(
        !ok && err.contains(&format!("step {t}: ")),
        "step {t}: {err}"
    );
}

#[test]
fn a_cut_off_or_unfinished_log_is_incomplete_not_corrupt() {
    let d = scratch("cut");
    let (log, lines) = game(&d);
    let text = std::fs::read_to_string(&log).unwrap();
    let cut = d.join("cut.jsonl");
    std::fs::write(&cut, &text[..text.len() - 25]).unwrap();
    let stdout = ok(&["replay", cut.to_str().unwrap()]);
    assert!(
        stdout.contains("INCOMPLETE: line 202 was cut off"),
        "{stdout}"
    );
    let out = coach(&["replay", cut.to_str().unwrap(), "--require-complete"]);
    assert!(!out.status.success());

    let (ok, stdout, _) = replay(&d, &lines[..150], &[]);
    assert!(
        ok && stdout.contains("149 steps replayed") && stdout.contains("no end record"),
        "{stdout}"
    );
}

#[test]
fn malformed_headers_name_line_and_field() {
    let d = scratch("header");
    let (_, base) = game(&d);
    let mut v = base.clone();
    v[0].as_object_mut().unwrap().remove("horizon");
    let (ok, _, err) = replay(&d, &v, &[]);
    assert!(
        !ok && err.contains("line 1: horizon: missing field `horizon`"),
        "{err}"
    );
    let mut v = base.clone();
    v[0]["state_every"] = json!("often");
    let (ok, _, err) = replay(&d, &v, &[]);
    assert!(
        !ok && err.contains("line 1: state_every: invalid type"),
        "{err}"
    );
    let mut v = base.clone();
    v[3]["joint_action"] = json!([[0, 0], "dance"]);
    let (ok, _, err) = replay(&d, &v, &[]);
    assert!(!ok && err.contains("line 4: joint_action"), "{err}");
}

#[test]
fn show_prints_one_frame_per_state() {
    let d = scratch("show");
    let (_, lines) = game(&d);
    let (ok, stdout, err) = replay(&d, &lines[..12], &["--show", "--fps", "0"]);
    assert!(ok, "{err}");
    let frames = stdout.lines().filter(|l| l.contains("  step ")).count();
    assert_eq!(frames, 12, "start state + 11 steps:\n{stdout}");
    assert!(stdout.contains("step 11/11"), "{stdout}");
}

/// A port nobody listens on now.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// `kill -9` of `coach serve` mid-game (the guarantee of `server::log_writer`): the log on disk
/// reads and replays, and holds every step but at most the last tick's, counted from the last state
/// the player was sent.
#[test]
fn a_killed_server_loses_at_most_the_last_tick() {
    use loadkit::client;
    let dir = scratch("killed");
    let data = dir.join("data");
    let config = dir.join("server.toml");
    std::fs::write(
        &config,
        "[game]\nlayout = \"cramped_room\"\nhorizon = 5000\ntick_ms = 20\nrobots = [\"greedy\"]\nseed = 7\n",
    )
    .unwrap();
    let port = free_port();
    let addr: std::net::SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_coach"))
        .args(["serve", "--game-only", "--config"])
        .arg(&config)
        .arg("--data")
        .arg(&data)
        .args(["--addr", &addr.to_string()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("coach serve starts");
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let seen = rt.block_on(async {
        let started = std::time::Instant::now();
        let token = loop {
            match client::new_session(addr, None).await {
                Ok(t) => break t,
                Err(e) => {
                    assert!(
                        started.elapsed() < std::time::Duration::from_secs(30),
                        "coach serve never answered: {e}"
                    );
                    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
                }
            }
        };
        let mut ws = client::connect(addr, &token).await.expect("the socket opens");
        let welcome = client::recv(&mut ws).await.unwrap().unwrap();
        assert_eq!(welcome["type"], "welcome", "{welcome}");
        client::send(&mut ws, &json!({"type": "start", "v": 1}))
            .await
            .unwrap();
        let mut seq = 0;
        loop {
            let m = client::recv(&mut ws).await.unwrap().expect("a frame");
            if m["type"] != "state" {
                continue;
            }
            let tick = m["tick"].as_u64().unwrap();
            seq += 1;
            let key = json!({"type": "action", "v": 1, "seq": seq, "action": "interact", "client_time": 0.0});
            client::send(&mut ws, &key).await.unwrap();
            if tick >= 60 {
                // SIGKILL at once: no shutdown, no end record.
                child.kill().unwrap();
                return tick;
            }
        }
    });
    child.wait().unwrap();
    let logs: Vec<_> = std::fs::read_dir(data.join("games"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    assert_eq!(logs.len(), 1, "{logs:?}");
    let text = std::fs::read_to_string(&logs[0]).unwrap();
    let log = sessionlog::read(&text).expect("a killed server's log reads");
    assert!(log.end.is_none(), "kill -9 writes no end record");
    sessionlog::verify(&log).expect("a killed server's log replays");
    // The state of tick `seen` came from step seen-1; the tick before wrote step seen-2 at the latest.
    let steps = log.steps.len() as u64;
    eprintln!("state {seen} seen, {steps} steps on disk");
    assert!(
        steps + 1 >= seen,
        "the log lost more than the last tick: {steps} steps on disk, the player saw tick {seen}"
    );
    // And its keys read back through the typed extra.
    let keyed = log
        .steps
        .iter()
        .filter(|s| sessionlog::StepExtra::of(&s.extra).unwrap().key.is_some())
        .count();
    assert!(keyed > 0, "no step applied a key");
}
