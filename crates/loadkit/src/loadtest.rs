//! The engine of `coach loadtest`: many simulated players against a running `coach serve`, one JSON
//! report of figures.
//!
//! Each player creates a session, opens the websocket, sends `start`, then presses a random key every
//! tick and answers pings; when a game ends it starts another, until the time is up. With
//! `humans_per_game` N every game has N simulated people, each on their own session and socket (the
//! server must be started with `[game] humans` naming N seats; it seats consecutive sessions at one
//! game), so `games` G opens G × N sockets. Players come from `sources` loopback addresses
//! (127.0.0.2, 127.0.0.3, ...; game g's people from address g mod `sources`), as real participants
//! come from many addresses, so the server's per-address limits meet the traffic they are made for;
//! the abuse, the `/metrics` and `/healthz` reads and the study participant come from the system's
//! address (127.0.0.1 for a loopback server), apart from every player. Figures:
//! - `state_latency_ms`: arrival time minus the `server_time` the tick stamped into the state message
//!   (same machine, same clock);
//! - `tick_lateness_ms`: from the server's own histogram (`GET /metrics`), the difference between a
//!   snapshot before and after the run, so only this run's ticks count;
//! - `rss_kb_per_game`: the server's resident memory growth with all games running, per game;
//! - `server_cpu` (with `pid`): the server's user and system CPU seconds from the first `/metrics`
//!   snapshot to the last, beside the wall seconds between them.
//!
//! The report is typed ([`crate::figures::Report`]), so a reader parses back what was printed.
//!
//! Abuse modes run alongside the players for the whole run ([`crate::abuse`], the same traffic as
//! the soak test): `sessions` anonymous session posts, `idle` silent sockets, `slow`
//! slow-header sockets, `fuzzers` websockets of fuzzed messages. Under abuse the figures add
//! `/healthz` latency (sampled every 100 ms), the server's open files (`pid`, else `/metrics`
//! `open_fds`) before, during and after, and with `participant` whether a new study participant
//! can still enter and get a game, 1.5 s before the end of the run.
//!
//! Run the server and the load test as separate processes so their timing does not mix.

use crate::figures::{
    AbuseOutcomes, Abused, CpuTimes, Health, Latency, MetricsSnapshot, ModeOutcome, OpenFds,
    Participant, Report, ServerCpu, TickLateness,
};
use crate::{abuse, client};
use anyhow::{bail, Context};
use rand::{Rng as _, SeedableRng};
use serde_json::{json, Value};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::time::Instant;

/// How many loopback source addresses players use by default against a server on IPv4 loopback.
pub const DEFAULT_SOURCES: usize = 64;

/// What one load test does (`coach loadtest`'s options).
#[derive(Clone, Debug)]
pub struct Plan {
    /// Server address.
    pub addr: SocketAddr,
    /// Concurrent games.
    pub games: usize,
    /// Simulated people per game, each with their own session and socket.
    pub humans_per_game: usize,
    /// How long to run.
    pub seconds: f64,
    /// Players join spread evenly over this many milliseconds.
    pub ramp_ms: u64,
    /// Seed of the players' random keys (and of the fuzzed messages).
    pub seed: u64,
    /// Abuse: anonymous `POST /api/session`s sent during the run.
    pub sessions: usize,
    /// Abuse: sockets that connect and send nothing, held for the run.
    pub idle: usize,
    /// Abuse: sockets that send a request head one byte at a time, held for the run.
    pub slow: usize,
    /// Milliseconds between a slow-header socket's bytes.
    pub slow_every_ms: u64,
    /// Abuse: websockets that each send 50 fuzzed messages.
    pub fuzzers: usize,
    /// Once the abuse is under way, enter the study as a new participant and check a game starts.
    pub participant: bool,
    /// The server's process id: its CPU time over the run and its open files, from /proc (else
    /// no CPU figure, and `/metrics` `open_fds`).
    pub pid: Option<u32>,
    /// Loopback source addresses the players' connections are bound to (127.0.0.2 upwards); 0 =
    /// the system's choice for every connection.
    pub sources: usize,
}

/// The players' source addresses for `sources` against `addr`: `sources` loopback addresses from
/// 127.0.0.2 up, or none (the system's choice) when `sources` is 0. A server that is not on
/// IPv4 loopback cannot be reached from them, so that is an error naming both.
pub fn source_addresses(addr: SocketAddr, sources: usize) -> anyhow::Result<Vec<IpAddr>> {
    if sources == 0 {
        return Ok(Vec::new());
    }
    let loopback_v4 = matches!(addr.ip(), IpAddr::V4(ip) if ip.is_loopback());
    if !loopback_v4 {
        bail!("--sources {sources}: source addresses are 127.0.0.x, which reach only a server on IPv4 loopback, not {addr} (use --sources 0)");
    }
    // 127.0.0.2 + i stays inside 127.0.0.0/8 (past .255 it runs on into 127.0.1.x).
    let most = (1usize << 24) - 3;
    if sources > most {
        bail!(
            "--sources {sources}: at most {most} loopback addresses (127.0.0.2 to 127.255.255.254)"
        );
    }
    let first = u32::from(Ipv4Addr::new(127, 0, 0, 2));
    Ok((0..sources as u32)
        .map(|i| IpAddr::V4(Ipv4Addr::from(first + i)))
        .collect())
}

/// The default number of source addresses for a server at `addr`: [`DEFAULT_SOURCES`] on IPv4
/// loopback, else 0 (the system's choice).
pub fn default_sources(addr: SocketAddr) -> usize {
    match addr.ip() {
        IpAddr::V4(ip) if ip.is_loopback() => DEFAULT_SOURCES,
        _ => 0,
    }
}

impl Plan {
    fn abusive(&self) -> bool {
        self.sessions + self.idle + self.slow + self.fuzzers > 0 || self.participant
    }
}

/// Counts shared by the player tasks.
#[derive(Default)]
struct Tally {
    completed: AtomicU64,
    errors: AtomicU64,
    states: AtomicU64,
    latencies_ms: Mutex<Vec<f64>>,
    first_error: Mutex<Option<String>>,
}

impl Tally {
    fn error(&self, what: String) {
        self.errors.fetch_add(1, Relaxed);
        let mut first = self.first_error.lock().unwrap_or_else(|p| p.into_inner());
        first.get_or_insert(what);
    }
}

/// Runs the load test and returns its report (as `coach loadtest` prints it, one JSON line).
pub async fn run(args: &Plan) -> anyhow::Result<Report> {
    if (args.games == 0 && !args.abusive()) || args.seconds <= 0.0 {
        bail!("--seconds must be positive, and --games too unless an abuse mode is given");
    }
    if args.humans_per_game == 0 {
        bail!("--humans-per-game must be at least 1");
    }
    let addr = args.addr;
    let sources = source_addresses(addr, args.sources)?;
    let before = metrics(addr)
        .await
        .with_context(|| format!("reading http://{addr}/metrics (is `coach serve` running?)"))?;
    let cpu_before = args.pid.and_then(CpuTimes::of);
    let tally = Arc::new(Tally::default());
    let start = Instant::now();
    let deadline = start + Duration::from_secs_f64(args.seconds);
    let fds_before = open_files(addr, args.pid).await;
    let abuse = Abuse::spawn(args, deadline);
    let people = args.games * args.humans_per_game;
    let humans = args.humans_per_game;
    let mut players = Vec::with_capacity(people);
    for i in 0..people {
        let tally = Arc::clone(&tally);
        let join_at = start + Duration::from_millis(args.ramp_ms * i as u64 / people as u64);
        let seed = args.seed.wrapping_add(i as u64);
        // The people of one game share an address, as a group in one lab would.
        let from = (!sources.is_empty()).then(|| sources[(i / humans) % sources.len()]);
        let target = Target { addr, from };
        players.push(tokio::spawn(async move {
            tokio::time::sleep_until(join_at).await;
            player(target, seed, humans, deadline, &tally).await;
        }));
    }
    // Sample memory once everyone has joined and played a little.
    let sample_at =
        (start + Duration::from_millis(args.ramp_ms) + Duration::from_secs(2)).min(deadline);
    tokio::time::sleep_until(sample_at).await;
    // A server whose connections are all taken (the idle-socket probe) may refuse this one: the
    // report then has no memory figure rather than no report.
    let during = tokio::time::timeout(Duration::from_secs(5), metrics(addr))
        .await
        .ok()
        .and_then(Result::ok);
    let fds_during = open_files(addr, args.pid).await;
    // The participant comes late in the run, when a flood has had its time, while the sockets
    // are still held.
    let late = deadline
        .checked_sub(Duration::from_millis(1500))
        .unwrap_or(deadline);
    let participant = if args.participant {
        tokio::time::sleep_until(late).await;
        Some(match participant_plays(addr, args.seed).await {
            Ok(game) => Participant {
                plays: true,
                game_id: Some(game),
                why: None,
            },
            Err(e) => Participant {
                plays: false,
                game_id: None,
                why: Some(e),
            },
        })
    } else {
        None
    };
    for p in players {
        let _ = p.await;
    }
    let abused = abuse.finish().await;
    let after = metrics_once_free(addr).await?;
    let cpu_after = args.pid.and_then(CpuTimes::of);
    let cpu_wall = start.elapsed().as_secs_f64();
    // Let the server close what the attackers left before counting its files again.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let fds_after = open_files(addr, args.pid).await;

    let lateness = after.buckets_since(&before);
    let mut lat =
        std::mem::take(&mut *tally.latencies_ms.lock().unwrap_or_else(|p| p.into_inner()));
    lat.sort_by(f64::total_cmp);
    // Games of this run only: a server may still hold paused games of an earlier run.
    let active = during
        .as_ref()
        .map_or(0, |d| d.games_active.saturating_sub(before.games_active));
    let rss_during = during.as_ref().and_then(|d| d.rss_kb);
    let per_game = match (before.rss_kb, rss_during) {
        (Some(b), Some(d)) if active > 0 => Some((d.saturating_sub(b)) as f64 / active as f64),
        _ => None,
    };
    let server_cpu = match (cpu_before, cpu_after) {
        (Some(b), Some(a)) => Some(ServerCpu {
            user_s: round2(a.user_s - b.user_s),
            system_s: round2(a.system_s - b.system_s),
            wall_s: round2(cpu_wall),
        }),
        _ => None,
    };
    let first_error = tally
        .first_error
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .take();
    Ok(Report {
        addr: addr.to_string(),
        games: args.games,
        humans_per_game: args.humans_per_game,
        sockets: people,
        seconds: args.seconds,
        sources: sources.len(),
        ramp_ms: args.ramp_ms,
        games_completed: tally.completed.load(Relaxed) / humans as u64,
        errors: tally.errors.load(Relaxed),
        first_error,
        state_messages: tally.states.load(Relaxed),
        tick_lateness_ms: TickLateness {
            p50: report::buckets_quantile_ms(&lateness, 0.50),
            p99: report::buckets_quantile_ms(&lateness, 0.99),
            p999: report::buckets_quantile_ms(&lateness, 0.999),
            max: lateness.last().map(|b| b[0] as f64 / 1000.0),
            ticks: lateness.iter().map(|b| b[1]).sum::<u64>(),
        },
        state_latency_ms: Latency {
            p50: report::quantile(&mut lat, 0.50).map(ms3),
            p99: report::quantile(&mut lat, 0.99).map(ms3),
            max: lat.last().copied().map(ms3),
        },
        games_during: active,
        rss_kb_before: before.rss_kb,
        rss_kb_during: rss_during,
        rss_kb_after: after.rss_kb,
        rss_kb_per_game: per_game.map(|x| (x * 10.0).round() / 10.0),
        robot_late: after.robot_late.saturating_sub(before.robot_late),
        frames_dropped: after.frames_dropped.saturating_sub(before.frames_dropped),
        server_cpu,
        abused: args.abusive().then_some(Abused {
            abuse: abused,
            participant,
            open_fds: OpenFds {
                before: fds_before,
                during: fds_during,
                after: fds_after,
            },
        }),
    })
}

/// The server's `GET /metrics`, read into the parts the load test uses.
async fn metrics(addr: SocketAddr) -> anyhow::Result<MetricsSnapshot> {
    let v = client::get_json(addr, "/metrics").await?;
    serde_json::from_value(v).context("reading the server's /metrics document")
}

/// `/metrics` once the server takes a connection again: the attackers are gone, so a server that
/// still refuses after 15 s is an error.
async fn metrics_once_free(addr: SocketAddr) -> anyhow::Result<MetricsSnapshot> {
    let give_up = Instant::now() + Duration::from_secs(15);
    loop {
        let got = tokio::time::timeout(Duration::from_secs(2), metrics(addr))
            .await
            .map_err(|_| anyhow::anyhow!("no answer in 2 s"))
            .and_then(|r| r);
        match got {
            Ok(m) => return Ok(m),
            Err(e) if Instant::now() >= give_up => {
                return Err(e).context("reading /metrics after the run (15 s of retries)")
            }
            Err(_) => tokio::time::sleep(Duration::from_millis(250)).await,
        }
    }
}

/// The abuse tasks of a run and the `/healthz` sampler.
struct Abuse {
    tasks: Vec<(&'static str, tokio::task::JoinHandle<abuse::Outcome>)>,
    health: Option<tokio::task::JoinHandle<Health>>,
}

impl Abuse {
    /// Starts every abuse mode `args` asks for, to run until `deadline`.
    fn spawn(args: &Plan, deadline: Instant) -> Abuse {
        let addr = args.addr;
        let hold = deadline.saturating_duration_since(Instant::now());
        let every = Duration::from_millis(args.slow_every_ms.max(1));
        let (sessions, idle, slow, fuzzers, seed) =
            (args.sessions, args.idle, args.slow, args.fuzzers, args.seed);
        let mut tasks = Vec::new();
        let mut add = |name: &'static str, n: usize, f: tokio::task::JoinHandle<abuse::Outcome>| {
            if n > 0 {
                tasks.push((name, f));
            } else {
                f.abort();
            }
        };
        add(
            "sessions",
            sessions,
            tokio::spawn(abuse::session_flood(addr, sessions)),
        );
        add(
            "idle",
            idle,
            tokio::spawn(abuse::idle_sockets(addr, idle, hold)),
        );
        add(
            "slow",
            slow,
            tokio::spawn(abuse::slow_headers(addr, slow, every, hold)),
        );
        add(
            "fuzzers",
            fuzzers,
            tokio::spawn(abuse::fuzz_messages(addr, fuzzers, 50, seed)),
        );
        let health = args
            .abusive()
            .then(|| tokio::spawn(sample_health(addr, deadline)));
        Abuse { tasks, health }
    }

    /// Each mode's outcome and the `/healthz` figures.
    async fn finish(self) -> AbuseOutcomes {
        let mut out = AbuseOutcomes::default();
        for (name, task) in self.tasks {
            let got = match task.await {
                Ok(o) => ModeOutcome::Done(o),
                Err(e) => ModeOutcome::Failed {
                    error: e.to_string(),
                },
            };
            let slot = match name {
                "sessions" => &mut out.sessions,
                "idle" => &mut out.idle,
                "slow" => &mut out.slow,
                _ => &mut out.fuzzers,
            };
            *slot = Some(got);
        }
        if let Some(h) = self.health {
            out.healthz = h.await.ok();
        }
        out
    }
}

/// `GET /healthz` every 100 ms until `deadline` (5 s at most each): latency p50/p99/max, failures.
async fn sample_health(addr: SocketAddr, deadline: Instant) -> Health {
    let (mut lat, mut failed) = (Vec::new(), 0u64);
    while Instant::now() < deadline {
        let t = Instant::now();
        match tokio::time::timeout(Duration::from_secs(5), client::get_json(addr, "/healthz")).await
        {
            Ok(Ok(_)) => lat.push(t.elapsed().as_secs_f64() * 1000.0),
            _ => failed += 1,
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    lat.sort_by(f64::total_cmp);
    Health {
        ok: lat.len(),
        failed,
        p50_ms: report::quantile(&mut lat, 0.50).map(ms3),
        p99_ms: report::quantile(&mut lat, 0.99).map(ms3),
        max_ms: lat.last().copied().map(ms3),
    }
}

/// The server's open files: `/proc/PID/fd` when the pid is given, else `/metrics` `open_fds`.
async fn open_files(addr: SocketAddr, pid: Option<u32>) -> Option<u64> {
    match pid {
        Some(pid) => std::fs::read_dir(format!("/proc/{pid}/fd"))
            .ok()
            .map(|d| d.count() as u64),
        None => metrics(addr).await.ok()?.open_fds,
    }
}

/// A new study participant enters, consents and asks for a game; the game's id once its
/// websocket says `welcome`, else what went wrong.
async fn participant_plays(addr: SocketAddr, seed: u64) -> Result<String, String> {
    let mut cookie: Option<String> = None;
    // Unique across runs against one data directory.
    let id = format!("loadtest{seed}t{}", now_ms() as u64);
    let steps = [
        ("/study/api/enter", json!({"participant": id})),
        ("/study/api/advance", json!({"event": "begin"})),
        (
            "/study/api/advance",
            json!({"event": "consent", "agreed": true}),
        ),
        ("/study/api/advance", json!({"event": "instructions-done"})),
        ("/study/api/play", Value::Null),
    ];
    let mut last = Value::Null;
    for (path, body) in steps {
        let headers: Vec<(&str, &str)> = cookie.iter().map(|c| ("Cookie", c.as_str())).collect();
        let body = if body.is_null() {
            String::new()
        } else {
            body.to_string()
        };
        let (status, head, text) =
            client::http_with_from(None, addr, "POST", path, &headers, &body)
                .await
                .map_err(|e| format!("{path}: {e}"))?;
        if status != 200 {
            return Err(format!(
                "{path}: status {status}: {}",
                text.chars().take(200).collect::<String>()
            ));
        }
        if let Some(set) = head.lines().find_map(|l| {
            l.split_once(':')
                .filter(|(k, _)| k.eq_ignore_ascii_case("set-cookie"))
                .map(|(_, v)| v.trim().to_string())
        }) {
            cookie = set.split(';').next().map(str::to_string);
        }
        last = serde_json::from_str(&text).unwrap_or(Value::Null);
    }
    let token = last["token"].as_str().ok_or("/study/api/play: no token")?;
    let mut ws = client::connect(addr, token)
        .await
        .map_err(|e| format!("websocket: {e}"))?;
    let welcome = tokio::time::timeout(Duration::from_secs(10), client::recv(&mut ws))
        .await
        .map_err(|_| "no welcome within 10 s".to_string())?
        .map_err(|e| format!("websocket: {e}"))?
        .ok_or("websocket closed before welcome")?;
    let _ = ws.close(None).await;
    match welcome["type"].as_str() {
        Some("welcome") => Ok(welcome["game_id"].as_str().unwrap_or("").to_string()),
        _ => Err(format!("expected welcome, got {welcome}")),
    }
}

/// Milliseconds since the Unix epoch, the clock the server stamps `server_time` with.
fn now_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64() * 1000.0)
        .unwrap_or(0.0)
}

/// Where a player's connections go, and the local address they come from.
#[derive(Clone, Copy)]
struct Target {
    addr: SocketAddr,
    from: Option<IpAddr>,
}

/// A latency in ms to three decimals, as the load test prints them.
fn ms3(ms: f64) -> f64 {
    (ms * 1000.0).round() / 1000.0
}

/// Seconds to two decimals (CPU times count in hundredths).
fn round2(s: f64) -> f64 {
    (s * 100.0).round() / 100.0
}

/// One simulated participant: plays games back to back until `deadline`.
async fn player(target: Target, seed: u64, humans: usize, deadline: Instant, tally: &Tally) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    while Instant::now() < deadline {
        match play_one(target, &mut rng, humans, deadline, tally).await {
            Ok(true) => {
                tally.completed.fetch_add(1, Relaxed);
            }
            Ok(false) => return, // time is up mid-game
            Err(e) => {
                tally.error(e.to_string());
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        }
    }
}

/// Plays one game; `Ok(true)` if it reached its end, `Ok(false)` if the deadline came first.
async fn play_one(
    target: Target,
    rng: &mut rand_chacha::ChaCha8Rng,
    humans: usize,
    deadline: Instant,
    tally: &Tally,
) -> anyhow::Result<bool> {
    let Target { addr, from } = target;
    let token = client::new_session_from(from, addr, Some("loadtest")).await?;
    let mut ws = client::connect_from(from, addr, &token).await?;
    let welcome = client::recv(&mut ws)
        .await?
        .context("closed before welcome")?;
    if welcome["type"] != "welcome" {
        bail!("expected welcome, got {welcome}");
    }
    let seats = welcome["people"].as_array().map_or(1, Vec::len);
    if seats != humans {
        bail!(
            "the server's games have {seats} person seat(s) but --humans-per-game is {humans} \
             (set `[game] humans` in the server's config)"
        );
    }
    let tick_ms = welcome["tick_ms"].as_f64().unwrap_or(150.0).max(1.0);
    client::send(&mut ws, &json!({"type": "start", "v": 1})).await?;
    let mut keys = tokio::time::interval(Duration::from_secs_f64(tick_ms / 1000.0));
    keys.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut seq = 0u64;
    let mut local = Vec::new();
    let result = loop {
        tokio::select! {
            _ = tokio::time::sleep_until(deadline) => break Ok(false),
            _ = keys.tick() => {
                seq += 1;
                let action = match rng.gen_range(0..6) {
                    0 => json!([0, -1]),
                    1 => json!([0, 1]),
                    2 => json!([1, 0]),
                    3 => json!([-1, 0]),
                    4 => json!([0, 0]),
                    _ => json!("interact"),
                };
                let msg = json!({"type": "action", "v": 1, "seq": seq, "action": action,
                                 "client_time": now_ms()});
                client::send(&mut ws, &msg).await?;
            }
            msg = client::recv(&mut ws) => {
                let arrived = now_ms();
                let Some(msg) = msg? else { bail!("socket closed before the game ended") };
                match msg["type"].as_str() {
                    Some("state") => {
                        tally.states.fetch_add(1, Relaxed);
                        if let Some(t) = msg["server_time"].as_f64() {
                            local.push(arrived - t);
                        }
                    }
                    Some("ping") => {
                        client::send(&mut ws, &json!({"type": "pong", "v": 1, "id": msg["id"],
                                                      "server_time": msg["server_time"]})).await?;
                    }
                    Some("end") => break Ok(true),
                    Some("error") => tally.error(format!("server error message: {msg}")),
                    _ => {}
                }
            }
        }
    };
    tally
        .latencies_ms
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .extend(local);
    let _ = ws.close(None).await;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_are_loopback_addresses_from_127_0_0_2_apart_from_the_measuring_address() {
        let addr: SocketAddr = "127.0.0.1:8080".parse().unwrap();
        let got = source_addresses(addr, 300).unwrap();
        assert_eq!(got.len(), 300);
        assert_eq!(got[0], IpAddr::from([127, 0, 0, 2]));
        assert_eq!(got[253], IpAddr::from([127, 0, 0, 255]));
        assert_eq!(got[254], IpAddr::from([127, 0, 1, 0]));
        assert!(got.iter().all(|ip| ip.is_loopback()));
        assert!(!got.contains(&IpAddr::from([127, 0, 0, 1])));
        assert!(source_addresses(addr, 0).unwrap().is_empty());
        assert!(source_addresses(addr, (1 << 24) - 3).is_ok());
        assert!(source_addresses(addr, (1 << 24) - 2).is_err());
    }

    #[test]
    fn sources_against_a_server_off_loopback_are_an_error_naming_it() {
        for addr in ["10.0.0.5:8080", "[::1]:8080"] {
            let addr: SocketAddr = addr.parse().unwrap();
            let e = source_addresses(addr, 4).unwrap_err().to_string();
            assert!(
                e.contains("--sources 4") && e.contains(&addr.to_string()),
                "{e}"
            );
            assert_eq!(default_sources(addr), 0);
        }
        assert_eq!(
            default_sources("127.0.0.1:1".parse().unwrap()),
            DEFAULT_SOURCES
        );
        assert_eq!(
            default_sources("127.3.2.1:1".parse().unwrap()),
            DEFAULT_SOURCES
        );
    }
}
