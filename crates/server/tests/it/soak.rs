//! A short soak under abuse: games are played while a flood of anonymous sessions, idle
//! sockets, slow-header sockets and fuzzed websocket messages arrives. Every game completes, the
//! open-file count returns to its baseline and every log verifies. Every run plays 40 games and
//! prints the p99 tick lateness; the slow run (`COACH_SLOW=1`, `testdata::slow`) plays 200 and also
//! holds p99 under a bound. `COACH_SOAK_GAMES=N` plays N (the longer run; `coach loadtest` is the
//! tool for a server elsewhere).
//!
//! The lateness bound (slow run, or any run given `COACH_SOAK_P99_MS`) is 50 ms by default: it catches the class of bug this test found (fsyncs on
//! the tick's worker: 187 ms) and is not a speed target. The 10 ms bar is a figure, printed
//! here and by `coach loadtest` (release build, a server of its own); `COACH_SOAK_P99_MS=10` applies
//! it to this run. The attackers, the 200 players and the server share one process and, in CI, two
//! cores, and the games tick at the default study's 150 ms. On an idle 2-core machine p99 was
//! 2.1-8.6 ms over 19 runs of this debug build (median 3 ms), but a fresh-clone CI run once measured
//! 11 ms: with the 10 ms bar as the default this test failed on the machine, not the server. At the
//! other tests' 20 ms tick the same 200 games are 10,000 steps a second and saturate both cores (p99
//! 16-33 ms).

use crate::study_support;

use loadkit::{abuse, client};
use serde_json::json;
use std::time::{Duration, Instant};
use study_support::*;

fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd").map_or(0, |d| d.count())
}

/// One participant: enters, consents, plays the tutorial game to its end with a cheap keyboard
/// (a key per state, cycling), so the test measures the server, not the players' thinking.
async fn participant(addr: std::net::SocketAddr, n: usize) -> (String, String) {
    let mut b = Browser::new(addr);
    arrive(&mut b, &format!("p{n}")).await;
    let p = b
        .ok("POST", "/study/api/play", serde_json::Value::Null)
        .await;
    let mut ws = client::connect(addr, p["token"].as_str().unwrap())
        .await
        .unwrap();
    let welcome = client::recv(&mut ws).await.unwrap().unwrap();
    assert_eq!(welcome["type"], "welcome", "{welcome}");
    client::send(&mut ws, &json!({"type": "start", "v": 1}))
        .await
        .unwrap();
    let keys = [
        json!([0, -1]),
        json!([1, 0]),
        json!("interact"),
        json!([0, 1]),
    ];
    let mut seq = 0u64;
    loop {
        let m = tokio::time::timeout(LIMIT, client::recv(&mut ws))
            .await
            .expect("a message in time")
            .unwrap()
            .expect("open socket");
        match m["type"].as_str() {
            Some("state") => {
                seq += 1;
                let a = json!({"type": "action", "v": 1, "seq": seq,
                               "action": keys[seq as usize % 4], "client_time": 0});
                let _ = client::send(&mut ws, &a).await;
            }
            Some("ping") => {
                let _ =
                    client::send(&mut ws, &json!({"type": "pong", "v": 1, "id": m["id"]})).await;
            }
            Some("end") => {
                return (
                    welcome["game_id"].as_str().unwrap().to_string(),
                    m["reason"].as_str().unwrap().to_string(),
                )
            }
            _ => {}
        }
    }
}

/// The server in a runtime of its own (its own worker threads), as in production, so the test's
/// clients do not run on the server's workers.
fn server_thread(
    cfg: server::ServerConfig,
    study: study::StudyConfig,
) -> (
    std::net::SocketAddr,
    tokio::sync::oneshot::Sender<()>,
    std::thread::JoinHandle<()>,
) {
    let (addr_tx, addr_rx) = std::sync::mpsc::channel();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let thread = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async move {
            let srv = server::study_web::start_study(cfg, study).await.unwrap();
            addr_tx.send(srv.server.addr).unwrap();
            let _ = stop_rx.await;
            srv.stop().await.unwrap();
        });
    });
    (addr_rx.recv().unwrap(), stop_tx, thread)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn games_complete_on_time_under_a_flood() {
    let long = testdata::slow_enabled();
    let games: usize = std::env::var("COACH_SOAK_GAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if long { 200 } else { 40 });
    let data = data_dir("soak");
    let mut cfg = server_config(&data);
    cfg.server.max_games = 400;
    // Strangers get plain games too, from their own pool (a quarter of max_games).
    cfg.server.plain_games_in_study = true;
    cfg.net.header_read_timeout_ms = 500;
    // Slow bodies are cut after a second (1 s + bytes / 500 B/s; they drip 5 B/s).
    cfg.net.body_timeout_ms = 2000;
    // Every client here is 127.0.0.1, players included: the per-address limits are tested alone.
    cfg.net.max_connections_per_ip = 5000;
    // The default study's tick (150 ms), as participants play; the other tests' 20 ms tick would be
    // 10,000 steps a second for 200 games, a CPU-saturation test of a debug build, not a soak.
    let toml = study_toml(1, 20, 20).replace("tick_ms = 20\n", "tick_ms = 150\n");
    assert!(toml.contains("tick_ms = 150\n"));
    let study = study::StudyConfig::parse("soak.toml", &toml).unwrap();
    let (addr, stop, thread) = server_thread(cfg, study);
    let baseline = open_fds();
    let t0 = Instant::now();

    // The abuse, all at once, while the games play (the same traffic as `coach loadtest`'s modes).
    let flood = tokio::spawn(abuse::session_flood(addr, 2000));
    let idle = tokio::spawn(abuse::idle_sockets(addr, 150, Duration::from_secs(2)));
    let slow = tokio::spawn(abuse::slow_headers(
        addr,
        150,
        Duration::from_millis(200),
        Duration::from_secs(2),
    ));
    let fuzz = tokio::spawn(abuse::fuzz_messages(addr, 20, 50, 10));
    let bodies = tokio::spawn(abuse::slow_bodies(
        addr,
        "/study/api/device-refusal",
        100,
        Duration::from_millis(200),
        Duration::from_secs(4),
    ));

    let mut players = tokio::task::JoinSet::new();
    for n in 0..games {
        players.spawn(participant(addr, n));
    }
    let mut ids = Vec::new();
    while let Some(r) = players.join_next().await {
        let (id, reason) = r.expect("a player panicked");
        assert_eq!(reason, "horizon", "game {id} did not complete");
        ids.push(id);
    }
    let flood = flood.await.unwrap();
    let refused = flood.tried - flood.accepted;
    let idle = idle.await.unwrap();
    let idle_held = idle.accepted;
    let slow = slow.await.unwrap();
    assert_eq!(
        slow.closed_by_server, slow.accepted,
        "slow-header sockets outlived the timeout"
    );
    fuzz.await.unwrap();
    let bodies = bodies.await.unwrap();
    assert_eq!(
        (bodies.accepted, bodies.closed_by_server),
        (bodies.tried, bodies.tried),
        "every slow body got 408 and was closed (net.body_timeout_ms)"
    );
    assert!(bodies.tried > 0, "some slow bodies got their heads in");
    let m = client::get_json(addr, "/metrics").await.unwrap();
    let p99 = m["tick_lateness"]["p99_ms"].as_f64().unwrap();
    println!(
        "soak: {games} games in {:?}; flood refused {refused}/2000; idle held {idle_held}; p99 lateness {p99} ms; max {} us",
        t0.elapsed(),
        m["tick_lateness"]["max_us"]
    );
    // A wall-clock bound: only in the slow run (CI's), or when asked for; otherwise a figure.
    let bound: Option<f64> = std::env::var("COACH_SOAK_P99_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .or(long.then_some(50.0));
    if let Some(bound) = bound {
        assert!(
            p99 < bound,
            "p99 tick lateness {p99} ms (bound {bound} ms): {m}"
        );
    }
    for id in &ids {
        let path = data.join("games").join(format!("{id}.jsonl"));
        let text = std::fs::read_to_string(&path).unwrap();
        let log = sessionlog::read(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(log.is_complete(), "{}", path.display());
        sessionlog::verify(&log).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
    // Idle and slow sockets are gone; what is left returns to the baseline.
    let t = Instant::now();
    loop {
        let now = open_fds();
        if now <= baseline + 2 {
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "{now} open files, baseline {baseline}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    stop.send(()).unwrap();
    tokio::task::spawn_blocking(move || thread.join().unwrap())
        .await
        .unwrap();
}
