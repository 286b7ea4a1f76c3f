//! Shared helpers of the study tests: a study server on 127.0.0.1:0 with a short test study, an
//! HTTP client that keeps the participant's cookie, and simulated participants whose keyboard is a
//! bot sending one action per tick over the real websocket.

#![allow(dead_code)] // each test file uses a different subset

use loadkit::client::{self, Socket};
use serde_json::{json, Value};
use server::study_web::{start_study, StudyServer};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// The admin token of the test study.
pub const ADMIN: &str = "test-admin-token-0123456789";

/// A short study: 15-step tutorial, `games` training games of 2 rounds of `round` steps, one
/// evaluation game of `eval` steps, 20 ms ticks, three conditions, two survey items.
pub fn study_toml(games: u32, round: u32, eval: u32) -> String {
    format!(
        r#"
[study]
name = "test-study"
seed = 7
tick_ms = 20
max_attempts = 2
# Every test client is 127.0.0.1: the entry throttle is tested on its own (study_flood.rs).
new_ids_per_ip_per_minute = 10000

[completion]
code = "TEST-CODE"

[admin]
token = "{ADMIN}"

[tutorial]
layout = "cramped_room"
steps = 15
robot = "stay"

[training]
layout = "teaching_kitchen"
games = {games}
rounds_per_game = 2
round_steps = {round}

[evaluation]
layout = "teaching_kitchen"
games = 1
steps = {eval}
partner = "greedy"
{tail}"#,
        tail = testdata::study_file::conditions_and_survey(7)
    )
}

/// A fresh, empty data directory under cargo's per-target temp dir.
pub fn data_dir(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("study-{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating the test data dir");
    dir
}

/// The server config of the tests: port 0, `data`, a short reconnect grace.
pub fn server_config(data: &Path) -> server::ServerConfig {
    let mut c = server::ServerConfig::default();
    c.server.addr = "127.0.0.1:0".parse().unwrap();
    c.server.data = data.to_path_buf();
    c.server.max_games = 64;
    c.game.layout = "cramped_room".into();
    c.game.robots = vec!["random".into()];
    c.net.reconnect_grace_ms = 3000;
    // Every test client is 127.0.0.1: the per-address request limit is tested on its own.
    c.net.request_burst = 1_000_000;
    c.net.requests_per_ip_per_s = 100_000;
    c
}

/// Starts the test study on `data` with `games` training games of rounds of `round` steps and an
/// evaluation of `eval` steps.
pub async fn start_with(data: &Path, games: u32, round: u32, eval: u32) -> StudyServer {
    let text = study_toml(games, round, eval);
    let study = study::StudyConfig::parse("test-study.toml", &text).expect("test study parses");
    start_study(server_config(data), study)
        .await
        .expect("study server starts")
}

/// Starts the test study on `data`: 2 training games, 40-step rounds and evaluation.
pub async fn start(data: &Path) -> StudyServer {
    start_with(data, 2, 40, 40).await
}

/// Time limit for anything a test waits on.
pub const LIMIT: Duration = Duration::from_secs(60);

/// One HTTP response.
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Reply {
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or(Value::Null)
    }
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

/// One HTTP/1.1 request with extra headers.
pub async fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: &str,
    headers: &[(&str, &str)],
) -> Reply {
    let mut stream = TcpStream::connect(addr).await.expect("connect");
    let mut req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n",
        body.len()
    );
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    req.push_str(body);
    stream.write_all(req.as_bytes()).await.expect("write");
    let mut raw = Vec::new();
    tokio::time::timeout(LIMIT, stream.read_to_end(&mut raw))
        .await
        .expect("answer in time")
        .expect("read");
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("header end");
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let mut body = raw[split + 4..].to_vec();
    let mut lines = head.lines();
    let status = lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|s| s.parse().ok())
        .expect("status");
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let chunked = headers
        .iter()
        .any(|(k, v)| k.eq_ignore_ascii_case("transfer-encoding") && v.contains("chunked"));
    if chunked {
        body = dechunk(&body);
    }
    Reply {
        status,
        headers,
        body: String::from_utf8_lossy(&body).to_string(),
    }
}

fn dechunk(mut s: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(i) = s.windows(2).position(|w| w == b"\r\n") {
        let n = usize::from_str_radix(std::str::from_utf8(&s[..i]).unwrap_or("0").trim(), 16)
            .unwrap_or(0);
        let rest = &s[i + 2..];
        if n == 0 || rest.len() < n {
            break;
        }
        out.extend_from_slice(&rest[..n]);
        s = rest[n..].strip_prefix(b"\r\n").unwrap_or(&rest[n..]);
    }
    out
}

/// A participant's browser: the server address and their cookie.
pub struct Browser {
    pub addr: SocketAddr,
    pub cookie: Option<String>,
}

impl Browser {
    pub fn new(addr: SocketAddr) -> Browser {
        Browser { addr, cookie: None }
    }

    /// A request carrying the cookie; keeps any cookie the server sets.
    pub async fn call(&mut self, method: &str, path: &str, body: Value) -> Reply {
        let body = if body.is_null() {
            String::new()
        } else {
            body.to_string()
        };
        let cookie = self.cookie.clone();
        let headers: Vec<(&str, &str)> = cookie.iter().map(|c| ("Cookie", c.as_str())).collect();
        let r = request(self.addr, method, path, &body, &headers).await;
        if let Some(set) = r.header("set-cookie") {
            self.cookie = set.split(';').next().map(str::to_string);
        }
        r
    }

    /// A call that must succeed; returns its JSON.
    pub async fn ok(&mut self, method: &str, path: &str, body: Value) -> Value {
        let r = self.call(method, path, body).await;
        assert_eq!(r.status, 200, "{method} {path}: {}", r.body);
        r.json()
    }
}

/// A simulated participant: a kitchen student of the teaching crate (a competence per role that
/// grows with practice) whose moves are the keys pressed, one action per tick.
pub struct Student {
    pub student: teaching::KitchenStudent,
    pub rng: bots::AgentRng,
}

impl Student {
    /// A student drawn from `seed`: low start competence, a learning rate per role.
    pub fn new(seed: u64) -> Student {
        use rand::{Rng as _, SeedableRng};
        let mut rng = bots::AgentRng::seed_from_u64(seed);
        let theta = [rng.gen_range(-2.5..-0.5), rng.gen_range(-2.5..-0.5)];
        let eta = [rng.gen_range(0.2..1.2), rng.gen_range(0.2..1.2)];
        Student {
            student: teaching::KitchenStudent::new(theta, eta),
            rng,
        }
    }

    /// The agent for a round in which the screen gives the participant `label` and the robot
    /// `robot_label`, and what the round teaches (`None`: tutorial and evaluation teach nothing).
    fn agent(
        &self,
        kitchen: &kitchen::Kitchen,
        label: &str,
        robot_label: &str,
        kind: &str,
    ) -> (Box<dyn bots::Agent>, Option<teaching::Practice>) {
        use teaching::{Practice, Role};
        let role = match label {
            "ingredients" => Some(Role::Ingredients),
            "delivery" => Some(Role::Delivery),
            _ => None,
        };
        let practice = match (kind, role, robot_label) {
            ("training", Some(r), _) => Some(Practice::Role(r)),
            ("training", None, "random") => Some(Practice::Solo),
            ("training", None, _) => Some(Practice::Assisted),
            _ => None,
        };
        let agent: Box<dyn bots::Agent> = match role {
            Some(r) => Box::new(self.student.role_agent(kitchen, r)),
            None => Box::new(self.student.full_task_agent(kitchen)),
        };
        (agent, practice)
    }
}

/// What happened in one played game.
#[derive(Debug, Clone)]
pub struct Played {
    pub game_id: String,
    pub steps: u32,
    pub score: f64,
    pub reason: String,
    pub roles: Value,
}

/// Plays the game of `token` with `student` on the participant's keyboard, one action per state;
/// stops after `stop_after` states when given (dropping the socket), else at the end, when the
/// student learns from the round.
pub async fn play_game(
    addr: SocketAddr,
    token: &str,
    stop_after: Option<u32>,
    student: &mut Student,
) -> Played {
    use rand::{Rng as _, SeedableRng};
    let mut ws = client::connect(addr, token).await.expect("websocket");
    let welcome = next(&mut ws).await;
    assert_eq!(welcome["type"], "welcome", "{welcome}");
    let me = welcome["player"].as_u64().unwrap() as usize;
    let roles = welcome["roles"].clone();
    let label = roles["labels"][me]
        .as_str()
        .unwrap_or("whole task")
        .to_string();
    let robot_label = roles["labels"][1 - me].as_str().unwrap_or("").to_string();
    let title = roles["title"].as_str().unwrap_or("");
    let kind = if title.starts_with("Training") {
        "training"
    } else {
        "other"
    };
    let layout = layouts::find(welcome["layout"]["name"].as_str().unwrap(), &[]).unwrap();
    let kitchen = kitchen::Kitchen::new(layout).unwrap();
    let (mut agent, practice) = student.agent(&kitchen, &label, &robot_label, kind);
    let mut rng = bots::AgentRng::seed_from_u64(student.rng.gen());
    let game_id = welcome["game_id"].as_str().unwrap().to_string();
    if welcome["started"] != true {
        client::send(&mut ws, &json!({"type": "start", "v": 1}))
            .await
            .unwrap();
    }
    let mut seq = 0u64;
    let mut seen = 0u32;
    let mut act = |state: &Value, seq: &mut u64| {
        let s = kitchen.state_from_json(state).expect("state parses");
        let a = agent.act(&kitchen, &s, me, &mut rng);
        *seq += 1;
        json!({"type": "action", "v": 1, "seq": *seq, "action": kitchen::action_to_json(a), "client_time": 0})
    };
    let first = act(&welcome["state"], &mut seq);
    client::send(&mut ws, &first).await.unwrap();
    loop {
        let m = match tokio::time::timeout(LIMIT, client::recv(&mut ws)).await {
            Ok(Ok(Some(m))) => m,
            other => panic!("game {game_id}: no message ({other:?})"),
        };
        match m["type"].as_str() {
            Some("state") => {
                seen += 1;
                if stop_after.is_some_and(|n| seen >= n) {
                    drop(ws);
                    return Played {
                        game_id,
                        steps: m["tick"].as_u64().unwrap() as u32,
                        score: m["score"].as_f64().unwrap(),
                        reason: "dropped".into(),
                        roles,
                    };
                }
                let msg = act(&m["state"], &mut seq);
                client::send(&mut ws, &msg).await.unwrap();
            }
            Some("ping") => {
                let pong = json!({"type": "pong", "v": 1, "id": m["id"]});
                client::send(&mut ws, &pong).await.unwrap();
            }
            Some("end") => {
                if let (Some(p), "horizon") = (practice, m["reason"].as_str().unwrap_or("")) {
                    student.student.learn(p, &mut student.rng);
                }
                return Played {
                    game_id,
                    steps: m["steps"].as_u64().unwrap() as u32,
                    score: m["score"].as_f64().unwrap(),
                    reason: m["reason"].as_str().unwrap().to_string(),
                    roles,
                };
            }
            _ => {}
        }
    }
}

/// The next message of `ws` (within [`LIMIT`]).
pub async fn next(ws: &mut Socket) -> Value {
    tokio::time::timeout(LIMIT, client::recv(ws))
        .await
        .expect("a message in time")
        .expect("readable")
        .expect("open socket")
}

/// Enters, consents, reads the instructions; returns the view after them.
pub async fn arrive(b: &mut Browser, id: &str) -> Value {
    let v = b
        .ok("POST", "/study/api/enter", json!({"participant": id}))
        .await;
    assert_eq!(v["stage"], "landing", "{v}");
    b.ok("POST", "/study/api/advance", json!({"event": "begin"}))
        .await;
    b.ok(
        "POST",
        "/study/api/advance",
        json!({"event": "consent", "agreed": true}),
    )
    .await;
    b.ok(
        "POST",
        "/study/api/advance",
        json!({"event": "instructions-done"}),
    )
    .await
}

/// Plays every remaining game with `student` and answers the survey; returns the games played and
/// the last view.
pub async fn finish(b: &mut Browser, student: &mut Student) -> (Vec<Played>, Value) {
    let mut played = Vec::new();
    loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        match v["stage"].as_str().unwrap() {
            "tutorial" | "training" | "evaluation" => {
                let p = b.ok("POST", "/study/api/play", Value::Null).await;
                let token = p["token"].as_str().unwrap().to_string();
                played.push(play_game(b.addr, &token, None, student).await);
            }
            "survey" => {
                let answers = json!({"event": "survey-submitted", "answers": {"helped": 5, "comments": "fine"}});
                b.ok("POST", "/study/api/advance", answers).await;
            }
            "complete" | "declined" => return (played, v),
            other => panic!("unexpected stage {other}: {v}"),
        }
    }
}

/// Joins the waiting room and polls it until the wait is over.
pub async fn wait_for_partner(b: &mut Browser) -> (Value, Duration) {
    let joined = std::time::Instant::now();
    let first = b.ok("POST", "/study/api/wait", json!({})).await;
    let mut v = first;
    while v["state"] == "waiting" {
        assert!(joined.elapsed() < LIMIT, "still waiting: {v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
        v = b.ok("GET", "/study/api/wait", Value::Null).await;
    }
    (v, joined.elapsed())
}

/// Plays the tutorial and every training game alone, up to the evaluation stage.
pub async fn play_to_evaluation(b: &mut Browser, id: &str, st: &mut Student) {
    loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        match v["stage"].as_str().unwrap() {
            "tutorial" | "training" => {
                let p = b.ok("POST", "/study/api/play", Value::Null).await;
                play_game(b.addr, p["token"].as_str().unwrap(), None, st).await;
            }
            "evaluation" => return,
            other => panic!("{id}: unexpected stage {other}: {v}"),
        }
    }
}

/// The files of a ustar archive (text files only).
pub fn untar(mut b: &[u8]) -> std::collections::HashMap<String, String> {
    let mut out = std::collections::HashMap::new();
    while b.len() >= 512 && b[0] != 0 {
        let field = |r: std::ops::Range<usize>| {
            String::from_utf8_lossy(&b[r])
                .trim_end_matches('\0')
                .to_string()
        };
        let (name, prefix) = (field(0..100), field(345..500));
        let size = usize::from_str_radix(field(124..135).trim(), 8).unwrap();
        let path = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}/{name}")
        };
        out.insert(
            path,
            String::from_utf8_lossy(&b[512..512 + size]).to_string(),
        );
        b = &b[512 + size.div_ceil(512) * 512..];
    }
    out
}
