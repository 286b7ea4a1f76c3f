//! `coach loadtest`: many simulated players against a running `coach serve`, one JSON line of figures.
//!
//! Each player creates a session, opens the websocket, sends `start`, then presses a random key every
//! tick and answers pings; when a game ends it starts another, until the time is up. Figures:
//! - `state_latency_ms`: arrival time minus the `server_time` the tick stamped into the state message
//!   (same machine, same clock);
//! - `tick_lateness_ms`: from the server's own histogram (`GET /metrics`), the difference between a
//!   snapshot before and after the run, so only this run's ticks count;
//! - `rss_kb_per_game`: the server's resident memory growth with all games running, per game.
//!
//! Run the server and the load test as separate processes so their timing does not mix.

use anyhow::{bail, Context};
use rand::{Rng as _, SeedableRng};
use serde_json::{json, Value};
use server::client;
use server::metrics::percentile_ms;
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::time::Instant;

/// Command-line options of `coach loadtest`.
#[derive(clap::Args)]
pub struct Args {
    /// Server address.
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// Simulated players (= concurrent games).
    #[arg(long, default_value_t = 10)]
    games: usize,
    /// How long to run.
    #[arg(long, default_value_t = 30.0)]
    seconds: f64,
    /// Players join spread evenly over this many milliseconds, as real participants would not all press
    /// start in the same millisecond.
    #[arg(long, default_value_t = 2000)]
    ramp_ms: u64,
    /// Seed of the players' random keys.
    #[arg(long, default_value_t = 0)]
    seed: u64,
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

/// Runs the load test and prints one JSON line.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.games == 0 || args.seconds <= 0.0 {
        bail!("--games and --seconds must be positive");
    }
    super::serve::runtime()?.block_on(load(args))
}

async fn load(args: Args) -> anyhow::Result<()> {
    let addr = args.addr;
    let before = client::get_json(addr, "/metrics")
        .await
        .with_context(|| format!("reading http://{addr}/metrics (is `coach serve` running?)"))?;
    let tally = Arc::new(Tally::default());
    let start = Instant::now();
    let deadline = start + Duration::from_secs_f64(args.seconds);
    let mut players = Vec::with_capacity(args.games);
    for i in 0..args.games {
        let tally = Arc::clone(&tally);
        let join_at = start + Duration::from_millis(args.ramp_ms * i as u64 / args.games as u64);
        let seed = args.seed.wrapping_add(i as u64);
        players.push(tokio::spawn(async move {
            tokio::time::sleep_until(join_at).await;
            player(addr, seed, deadline, &tally).await;
        }));
    }
    // Sample memory once everyone has joined and played a little.
    let sample_at =
        (start + Duration::from_millis(args.ramp_ms) + Duration::from_secs(2)).min(deadline);
    tokio::time::sleep_until(sample_at).await;
    let during = client::get_json(addr, "/metrics").await?;
    for p in players {
        let _ = p.await;
    }
    let after = client::get_json(addr, "/metrics").await?;

    let lateness = bucket_diff(&before, &after);
    let mut lat =
        std::mem::take(&mut *tally.latencies_ms.lock().unwrap_or_else(|p| p.into_inner()));
    lat.sort_by(f64::total_cmp);
    let rss = |m: &Value| m["rss_kb"].as_u64();
    // Games of this run only: a server may still hold paused games of an earlier run.
    let active = during["games_active"]
        .as_u64()
        .unwrap_or(0)
        .saturating_sub(before["games_active"].as_u64().unwrap_or(0));
    let per_game = match (rss(&before), rss(&during)) {
        (Some(b), Some(d)) if active > 0 => Some((d.saturating_sub(b)) as f64 / active as f64),
        _ => None,
    };
    let counter = |k: &str| {
        after[k]
            .as_u64()
            .unwrap_or(0)
            .saturating_sub(before[k].as_u64().unwrap_or(0))
    };
    let report = json!({
        "addr": addr.to_string(),
        "games": args.games,
        "seconds": args.seconds,
        "ramp_ms": args.ramp_ms,
        "games_completed": tally.completed.load(Relaxed),
        "errors": tally.errors.load(Relaxed),
        "first_error": *tally.first_error.lock().unwrap_or_else(|p| p.into_inner()),
        "state_messages": tally.states.load(Relaxed),
        "tick_lateness_ms": {
            "p50": percentile_ms(&lateness, 0.50),
            "p99": percentile_ms(&lateness, 0.99),
            "max": lateness.last().map(|b| b[0] as f64 / 1000.0),
            "ticks": lateness.iter().map(|b| b[1]).sum::<u64>(),
        },
        "state_latency_ms": {
            "p50": quantile(&mut lat, 0.50),
            "p99": quantile(&mut lat, 0.99),
            "max": lat.last().map(|x| (x * 1000.0).round() / 1000.0),
        },
        "games_during": active,
        "rss_kb_before": rss(&before),
        "rss_kb_during": rss(&during),
        "rss_kb_after": rss(&after),
        "rss_kb_per_game": per_game.map(|x| (x * 10.0).round() / 10.0),
        "robot_late": counter("robot_late"),
        "frames_dropped": counter("frames_dropped"),
    });
    println!("{report}");
    Ok(())
}

/// The tick-lateness buckets recorded between two `/metrics` snapshots, as `[upper_us, count]`.
fn bucket_diff(before: &Value, after: &Value) -> Vec<[u64; 2]> {
    let read = |m: &Value| -> BTreeMap<u64, u64> {
        m["tick_lateness"]["buckets"]
            .as_array()
            .map(|bs| {
                bs.iter()
                    .filter_map(|b| Some((b[0].as_u64()?, b[1].as_u64()?)))
                    .collect()
            })
            .unwrap_or_default()
    };
    let b = read(before);
    read(after)
        .into_iter()
        .map(|(edge, n)| [edge, n.saturating_sub(b.get(&edge).copied().unwrap_or(0))])
        .filter(|b| b[1] > 0)
        .collect()
}

/// The `q` quantile of the latencies in ms to three decimals (None without samples).
fn quantile(lat: &mut [f64], q: f64) -> Option<f64> {
    (!lat.is_empty()).then(|| (super::bench::quantile(lat, q) * 1000.0).round() / 1000.0)
}

/// One simulated participant: plays games back to back until `deadline`.
async fn player(addr: SocketAddr, seed: u64, deadline: Instant, tally: &Tally) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    while Instant::now() < deadline {
        match play_one(addr, &mut rng, deadline, tally).await {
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
    addr: SocketAddr,
    rng: &mut rand_chacha::ChaCha8Rng,
    deadline: Instant,
    tally: &Tally,
) -> anyhow::Result<bool> {
    let token = client::new_session(addr, Some("loadtest")).await?;
    let mut ws = client::connect(addr, &token).await?;
    let welcome = client::recv(&mut ws)
        .await?
        .context("closed before welcome")?;
    if welcome["type"] != "welcome" {
        bail!("expected welcome, got {welcome}");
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
                                 "client_time": server::protocol::now_ms()});
                client::send(&mut ws, &msg).await?;
            }
            msg = client::recv(&mut ws) => {
                let arrived = server::protocol::now_ms();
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
