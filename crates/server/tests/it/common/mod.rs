//! Shared helpers: a server on 127.0.0.1:0 with fast ticks and a private data directory, and a player.

#![allow(dead_code)] // each test file uses a different subset

use loadkit::client::{self, Socket};
use serde_json::{json, Value};
use server::{RunningServer, ServerConfig};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

/// A fresh, empty data directory under cargo's per-target temp dir.
pub fn data_dir(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("server-{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating the test data dir");
    dir
}

/// A config for tests: cramped_room against a random robot, `horizon` steps of `tick_ms`.
pub fn config(name: &str, horizon: u32, tick_ms: u64) -> ServerConfig {
    let mut c = ServerConfig::default();
    c.server.addr = "127.0.0.1:0".parse().unwrap();
    c.server.data = data_dir(name);
    c.game.layout = "cramped_room".into();
    c.game.robots = vec!["random".into()];
    c.game.horizon = horizon;
    c.game.tick_ms = tick_ms;
    c.game.seed = Some(7);
    // Every test client is 127.0.0.1: the per-address request limit is tested on its own.
    c.net.request_burst = 1_000_000;
    c.net.requests_per_ip_per_s = 100_000;
    c
}

/// Starts a server for `config`.
pub async fn start(config: ServerConfig) -> RunningServer {
    server::start_default(config).await.expect("server starts")
}

/// Time limit for anything a test waits on, so a bug fails the test instead of hanging it.
pub const LIMIT: Duration = Duration::from_secs(20);

/// The next message, failing the test on timeout or close.
pub async fn next(ws: &mut Socket) -> Value {
    tokio::time::timeout(LIMIT, client::recv(ws))
        .await
        .expect("a message within the time limit")
        .expect("a readable message")
        .expect("the socket is open")
}

/// The next message of type `ty`, answering pings and skipping states on the way.
pub async fn next_of(ws: &mut Socket, ty: &str) -> Value {
    loop {
        let m = next(ws).await;
        if m["type"] == ty {
            return m;
        }
        if m["type"] == "ping" {
            pong(ws, &m).await;
        }
    }
}

/// Answers a server ping.
pub async fn pong(ws: &mut Socket, ping: &Value) {
    client::send(
        ws,
        &json!({"type": "pong", "v": 1, "id": ping["id"], "server_time": ping["server_time"]}),
    )
    .await
    .expect("sending pong");
}

/// Creates a session and connects; returns the token, the socket and the welcome.
pub async fn join(addr: SocketAddr) -> (String, Socket, Value) {
    let token = client::new_session(addr, Some("tester"))
        .await
        .expect("session");
    let mut ws = client::connect(addr, &token).await.expect("websocket");
    let welcome = next(&mut ws).await;
    assert_eq!(welcome["type"], "welcome", "{welcome}");
    (token, ws, welcome)
}

/// Sends `start`.
pub async fn start_game(ws: &mut Socket) {
    client::send(ws, &json!({"type": "start", "v": 1}))
        .await
        .expect("sending start");
}

/// Sends an action.
pub async fn act(ws: &mut Socket, seq: u64, action: Value) {
    try_act(ws, seq, action).await.expect("sending action");
}

/// Sends an action; fails if the server has closed the socket meanwhile.
pub async fn try_act(ws: &mut Socket, seq: u64, action: Value) -> std::io::Result<()> {
    let msg = json!({"type": "action", "v": 1, "seq": seq, "action": action, "client_time": 1000.0 + seq as f64});
    client::send(ws, &msg).await
}

/// Plays until `end`, pressing a key after every state (cycling through all six actions) and
/// answering pings; returns the state messages and the end message.
pub async fn play_to_end(ws: &mut Socket, mut seq: u64) -> (Vec<Value>, Value) {
    let keys = [
        json!([0, -1]),
        json!([1, 0]),
        json!("interact"),
        json!([0, 1]),
        json!([-1, 0]),
        json!([0, 0]),
    ];
    let mut states = Vec::new();
    loop {
        let m = next(ws).await;
        match m["type"].as_str() {
            Some("state") => {
                states.push(m);
                seq += 1;
                // After the last state the server may already be closing; the `end` is still ahead.
                let _ = try_act(ws, seq, keys[seq as usize % keys.len()].clone()).await;
            }
            Some("ping") => pong(ws, &m).await,
            Some("end") => return (states, m),
            Some("error") => panic!("unexpected error message: {m}"),
            _ => {}
        }
    }
}

/// The log of `game_id`, read and verified by replay; panics with the divergence otherwise.
pub fn verified_log(data: &Path, game_id: &str) -> (sessionlog::Log, sessionlog::VerifySummary) {
    let path = data.join("games").join(format!("{game_id}.jsonl"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let log = sessionlog::read(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let summary = sessionlog::verify(&log).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (log, summary)
}

/// A websocket game that waits `wait` before `start` still plays to its horizon (the
/// connection-level timeouts time request heads, not websockets).
pub async fn plays_after_waiting(addr: SocketAddr, wait: std::time::Duration) {
    let (_, mut ws, _) = join(addr).await;
    tokio::time::sleep(wait).await;
    start_game(&mut ws).await;
    let (_, end) = play_to_end(&mut ws, 0).await;
    assert_eq!(end["reason"], "horizon");
}
