//! Games a participant does not play: one never started (the ticket opened and left before `start`)
//! uses an attempt like one cut short, so asking again and again cannot go on without end (issue
//! 22); once `max_attempts` are used the game is skipped and the export flags the participant. A
//! game played without a key does not count either.

use crate::study_support;

use loadkit::client;
use serde_json::Value;
use std::time::Duration;
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn leaving_before_start_uses_an_attempt_and_is_flagged() {
    let data = data_dir("skip");
    let mut cfg = server_config(&data);
    cfg.net.reconnect_grace_ms = 100;
    let study = study::StudyConfig::parse("t.toml", &study_toml(1, 20, 20)).unwrap();
    let server = server::study_web::start_study(cfg, study).await.unwrap();
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    arrive(&mut b, "skipper").await;
    // max_attempts is 2; leave before start twice.
    for round in 1..=2u64 {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        assert_eq!(v["stage"], "tutorial", "round {round}: {v}");
        assert_eq!(v["game"]["attempt"], round, "round {round}: {v}");
        let p = b.ok("POST", "/study/api/play", Value::Null).await;
        let mut ws = client::connect(addr, p["token"].as_str().unwrap())
            .await
            .unwrap();
        assert_eq!(
            client::recv(&mut ws).await.unwrap().unwrap()["type"],
            "welcome"
        );
        drop(ws);
        // The game ends after the grace period; the page then sees the next attempt.
        let t = std::time::Instant::now();
        loop {
            tokio::time::sleep(Duration::from_millis(100)).await;
            let v = b.ok("GET", "/study/api/state", Value::Null).await;
            if v["game"]["attempt"] != round || v["stage"] != "tutorial" {
                break;
            }
            assert!(t.elapsed() < LIMIT, "the abandoned game never ended");
        }
    }
    // Both attempts used without playing: the study moves on, and the export flags it.
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "training", "{v}");
    let t = study::export::tables(&data).unwrap();
    let row = &t.participants[0];
    assert_eq!((row.skipped_games, row.flagged), (1, true), "{row:?}");
    let tutorial: Vec<_> = t.games.iter().filter(|g| g.kind == "tutorial").collect();
    assert_eq!(tutorial.len(), 2);
    assert!(
        tutorial
            .iter()
            .all(|g| g.status == "aborted" && g.abort_reason.starts_with("not_started: ")),
        "{tutorial:?}"
    );
    // Their empty logs are not kept.
    assert!(!data.join("participants/skipper/tutorial.1.jsonl").exists());
    // The next game plays as usual.
    let mut st = Student::new(5);
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let played = play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
    assert_eq!(played.reason, "horizon");
    server.stop().await.unwrap();
}

/// Connects to the game of `token`, starts it and presses nothing until it ends; returns the end.
async fn idle_through(addr: std::net::SocketAddr, token: &str) -> Value {
    let mut ws = client::connect(addr, token).await.unwrap();
    assert_eq!(
        client::recv(&mut ws).await.unwrap().unwrap()["type"],
        "welcome"
    );
    client::send(&mut ws, &serde_json::json!({"type": "start", "v": 1}))
        .await
        .unwrap();
    loop {
        let m = tokio::time::timeout(LIMIT, client::recv(&mut ws))
            .await
            .expect("a message in time")
            .unwrap()
            .expect("open socket");
        if m["type"] == "end" {
            return m;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_game_played_without_a_key_does_not_count_and_is_flagged() {
    let data = data_dir("idle-play");
    let server = start_with(&data, 1, 20, 20).await;
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    arrive(&mut b, "idler").await;
    for attempt in 1..=2u64 {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        assert_eq!(v["stage"], "tutorial", "attempt {attempt}: {v}");
        assert_eq!(v["game"]["attempt"], attempt, "{v}");
        let p = b.ok("POST", "/study/api/play", Value::Null).await;
        let end = idle_through(addr, p["token"].as_str().unwrap()).await;
        assert_eq!(end["reason"], "horizon", "{end}");
    }
    // Both attempts used up without play: the study moves on, and the export says so.
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "training", "{v}");
    assert_eq!(v["played"].as_array().map(Vec::len), Some(0), "{v}");
    let t = study::export::tables(&data).unwrap();
    let row = &t.participants[0];
    assert_eq!((row.skipped_games, row.flagged), (1, true), "{row:?}");
    let tutorial: Vec<_> = t.games.iter().filter(|g| g.kind == "tutorial").collect();
    assert_eq!(tutorial.len(), 2);
    assert!(
        tutorial
            .iter()
            .all(|g| g.status == "aborted" && g.abort_reason.starts_with("too_little_play")),
        "{tutorial:?}"
    );
    server.stop().await.unwrap();
}

/// Connects to the game of `token` and leaves before pressing Start; waits until the page's
/// state moves past `attempt`.
async fn leave_unstarted(b: &mut Browser, addr: std::net::SocketAddr, attempt: u64) {
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let mut ws = client::connect(addr, p["token"].as_str().unwrap())
        .await
        .unwrap();
    assert_eq!(
        client::recv(&mut ws).await.unwrap().unwrap()["type"],
        "welcome"
    );
    drop(ws);
    let t = std::time::Instant::now();
    loop {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        if v["game"]["attempt"] != attempt {
            break;
        }
        assert!(t.elapsed() < LIMIT, "the abandoned game never ended");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn never_started_then_idle_uses_both_attempts_and_the_progress_tells_the_truth() {
    let data = data_dir("unstarted-idle");
    let mut cfg = server_config(&data);
    cfg.net.reconnect_grace_ms = 100;
    let study = study::StudyConfig::parse("t.toml", &study_toml(1, 20, 20)).unwrap();
    let server = server::study_web::start_study(cfg, study).await.unwrap();
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    arrive(&mut b, "sleeper").await;
    // Never started: the first attempt (asking for games and never playing cannot go on without
    // end), offered again.
    leave_unstarted(&mut b, addr, 1).await;
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "tutorial", "offered again: {v}");
    assert_eq!(v["progress"]["done"], 0, "nothing played yet: {v}");
    assert_eq!(v["progress"]["skipped"], 0, "{v}");
    // Idle through the retry: the last attempt. The default rule moves on to training, and the
    // practice is marked skipped, not ticked.
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    idle_through(addr, p["token"].as_str().unwrap()).await;
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "training", "{v}");
    assert_eq!(v["progress"]["done"], 0, "{v}");
    assert_eq!(v["progress"]["skipped"], 1, "{v}");
    assert_eq!(
        v["progress"]["skipped_kinds"],
        serde_json::json!(["tutorial"]),
        "{v}"
    );
    // The card's start limit comes with the texts.
    let t = b.ok("GET", "/study/api/texts", Value::Null).await;
    assert_eq!(
        t["start_timeout_ms"], server.server.app.config.net.start_timeout_ms,
        "{t}"
    );
    server.stop().await.unwrap();
}
