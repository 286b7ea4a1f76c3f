//! Helpers the `coach` end-to-end tests share: running the built binary, fresh scratch directories,
//! the greedy game on cramped_room that most log tests start from, and a `coach serve` child.

// Each test file is its own crate and uses a subset of these.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Runs the built `coach` binary with `args` and collects its output.
pub fn coach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coach"))
        .args(args)
        .output()
        .expect("coach runs")
}

/// The standard error of a run, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `coach ARGS`, which must succeed, and returns its standard output.
pub fn ok(args: &[&str]) -> String {
    let out = coach(args);
    assert!(
        out.status.success(),
        "coach {args:?} failed: {}",
        stderr(&out)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// A fresh, empty scratch directory `suite/name` under cargo's per-target temporary directory.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(suite)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Plays greedy against greedy on cramped_room for `horizon` steps (plus any `extra` play
/// arguments) into the session log `log`.
pub fn play_greedy(log: &Path, horizon: u32, extra: &[&str]) {
    let horizon = horizon.to_string();
    let mut args = vec![
        "play",
        "--layout",
        "cramped_room",
        "--agents",
        "greedy,greedy",
        "--horizon",
        &horizon,
        "--out",
        log.to_str().unwrap(),
    ];
    args.extend(extra);
    ok(&args);
}

/// The records of a session log, one JSON value per line.
pub fn json_lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `coach export --to human-trials-csv DATA OUT`, which must succeed; the games coach reads back.
pub fn export_human_trials(data: &Path, out: &Path) -> Vec<trajectories::HumanGame> {
    ok(&[
        "export",
        "--to",
        "human-trials-csv",
        data.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(out).unwrap();
    trajectories::human_trials_from_csv(&text).expect("coach reads its export back")
}

/// A `coach serve --game-only` child, stopped (SIGTERM, then waited for) when dropped.
pub struct Server(pub Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.0.id().to_string()])
            .status();
        let _ = self.0.wait();
    }
}

/// Starts `coach serve --game-only --config CONFIG --data DATA` on a free loopback port and waits
/// until it is healthy; returns the child and its address.
pub fn serve_game_only(config: &std::path::Path, data: &std::path::Path) -> (Server, String) {
    let addr = format!("127.0.0.1:{}", free_port());
    let child = Command::new(env!("CARGO_BIN_EXE_coach"))
        .args(["serve", "--game-only", "--config"])
        .arg(config)
        .arg("--data")
        .arg(data)
        .args(["--addr", &addr])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("coach serve starts");
    let mut server = Server(child);
    healthy(&addr, &mut server.0);
    (server, addr)
}

/// A port nobody listens on now.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// Waits until `/healthz` answers 200 at `addr`.
pub fn healthy(addr: &str, server: &mut Child) {
    let started = Instant::now();
    loop {
        if let Some(status) = server.try_wait().unwrap() {
            panic!("coach serve exited early: {status}");
        }
        let answer = TcpStream::connect(addr).ok().and_then(|mut s| {
            s.set_read_timeout(Some(Duration::from_secs(2))).ok()?;
            s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
                .ok()?;
            let mut text = String::new();
            s.read_to_string(&mut text).ok()?;
            Some(text)
        });
        if answer.is_some_and(|t| t.starts_with("HTTP/1.1 200")) {
            return;
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "coach serve never answered /healthz at {addr}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}
