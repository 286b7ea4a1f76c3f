//! A short soak under abuse: 200 games are played while a flood of anonymous sessions, idle
//! sockets, slow-header sockets and fuzzed websocket messages arrives. Every game completes, p99
//! tick lateness stays under a bound, the open-file count returns to its baseline and every log
//! verifies. `COACH_SOAK_GAMES=N` plays more (the longer run; `coach loadtest` is the tool for a
//! server elsewhere).
//!
//! The lateness bound is 25 ms by default (`COACH_SOAK_P99_MS` sets another). The attackers, the 200
//! players and the server share one process and, in CI, two cores, and the study store's fsyncs still
//! run under `block_in_place` on the async workers: measured p99 is 4-13 ms, so the 10 ms bar of a
//! server measured from another process is not asserted here yet. The bound still catches the class
//! of bug this test found (fsyncs on the tick's worker: 187 ms).

mod study_support;

use futures_util::SinkExt;
use rand::{Rng, SeedableRng};
use serde_json::json;
use server::client;
use std::time::{Duration, Instant};
use study_support::*;
use tokio::io::AsyncWriteExt;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;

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
    cfg: server::Config,
    study: study::Config,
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
            let srv = server::study::start_study(cfg, study).await.unwrap();
            addr_tx.send(srv.server.addr).unwrap();
            let _ = stop_rx.await;
            srv.stop().await.unwrap();
        });
    });
    (addr_rx.recv().unwrap(), stop_tx, thread)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn games_complete_on_time_under_a_flood() {
    let games: usize = std::env::var("COACH_SOAK_GAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let data = data_dir("soak");
    let mut cfg = server_config(&data);
    cfg.server.max_games = 400;
    // Strangers get plain games too, from their own pool (a quarter of max_games).
    cfg.server.plain_games_in_study = true;
    cfg.net.header_read_timeout_ms = 500;
    // Every client here is 127.0.0.1, players included: the per-address limits are tested alone.
    cfg.net.max_connections_per_ip = 5000;
    let study = study::Config::parse("soak.toml", &study_toml(1, 20, 20)).unwrap();
    let (addr, stop, thread) = server_thread(cfg, study);
    let baseline = open_fds();
    let t0 = Instant::now();

    // The abuse, all at once, while the games play.
    let flood = tokio::spawn(async move {
        let mut refused = 0;
        for _ in 0..2000 {
            if client::new_session(addr, None).await.is_err() {
                refused += 1;
            }
        }
        refused
    });
    let idle = tokio::spawn(async move {
        let mut held = Vec::new();
        for _ in 0..150 {
            if let Ok(s) = TcpStream::connect(addr).await {
                held.push(s);
            }
        }
        tokio::time::sleep(Duration::from_secs(2)).await;
        held.len()
    });
    let slow = tokio::spawn(async move {
        let mut held = Vec::new();
        for _ in 0..150 {
            if let Ok(s) = TcpStream::connect(addr).await {
                held.push(s);
            }
        }
        for _ in 0..10 {
            for s in held.iter_mut() {
                let _ = s.write_all(b"X").await;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    });
    let fuzz = tokio::spawn(async move {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
        for _ in 0..20 {
            let token = match client::new_session(addr, None).await {
                Ok(t) => t,
                Err(_) => continue,
            };
            let Ok(mut ws) = client::connect(addr, &token).await else {
                continue;
            };
            for _ in 0..50 {
                let n = rng.gen_range(0..200);
                let bytes: Vec<u8> = (0..n).map(|_| rng.gen()).collect();
                let msg = match rng.gen_range(0..4) {
                    0 => Message::Binary(bytes.into()),
                    1 => Message::Text(String::from_utf8_lossy(&bytes).into_owned().into()),
                    2 => Message::Text(
                        json!({"type": "action", "v": 1, "seq": rng.gen::<i64>(), "action": [rng.gen_range(-3..3), 9]})
                            .to_string()
                            .into(),
                    ),
                    _ => Message::Text("[".repeat(n + 1).into()),
                };
                if ws.send(msg).await.is_err() {
                    break;
                }
            }
        }
    });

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
    let refused = flood.await.unwrap();
    let idle_held = idle.await.unwrap();
    slow.await.unwrap();
    fuzz.await.unwrap();
    let m = client::get_json(addr, "/metrics").await.unwrap();
    let p99 = m["tick_lateness"]["p99_ms"].as_f64().unwrap();
    println!(
        "soak: {games} games in {:?}; flood refused {refused}/2000; idle held {idle_held}; p99 lateness {p99} ms; max {} us",
        t0.elapsed(),
        m["tick_lateness"]["max_us"]
    );
    let bound: f64 = std::env::var("COACH_SOAK_P99_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(25.0);
    assert!(
        p99 < bound,
        "p99 tick lateness {p99} ms (bound {bound} ms): {m}"
    );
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
