//! A dropped connection pauses the game; the same token resumes it within the grace period, and past
//! it the game ends with reason `disconnect_timeout`. Idle sockets are closed, and a game whose player
//! never sends `start` ends with reason `start_timeout`.

use crate::common;

use common::*;
use futures_util::StreamExt;
use loadkit::client;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

#[tokio::test]
async fn reconnecting_within_grace_resumes_the_same_game_at_the_same_step() {
    let mut cfg = config("resume", 40, 10);
    cfg.net.reconnect_grace_ms = 10_000;
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let (token, mut ws, welcome) = join(srv.addr).await;
    start_game(&mut ws).await;
    let mut seen = 0;
    for _ in 0..5 {
        seen = next_of(&mut ws, "state").await["tick"].as_u64().unwrap();
    }
    drop(ws);
    // 30 ticks' worth of time: an unpaused game would be nearly over.
    tokio::time::sleep(Duration::from_millis(300)).await;

    let mut ws = client::connect(srv.addr, &token).await.unwrap();
    let again = next_of(&mut ws, "welcome").await;
    assert_eq!(again["game_id"], welcome["game_id"]);
    assert_eq!(again["started"], true);
    let at = again["tick"].as_u64().unwrap();
    // The game stopped within a few ticks of the drop (a loaded machine may notice the drop late);
    // the log below shows it did not move while paused.
    assert!(
        (seen..seen + 20).contains(&at),
        "paused at {at}, last seen {seen}"
    );
    assert_eq!(next_of(&mut ws, "resumed").await["reason"], "reconnected");
    let (states, end) = play_to_end(&mut ws, 100).await;
    assert_eq!(states.first().unwrap()["tick"].as_u64().unwrap(), at + 1);
    assert_eq!(end["reason"], "horizon");
    srv.stop().await.unwrap();

    let (log, s) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert_eq!(
        (s.steps, s.end_reason.map(|r| r.as_str())),
        (40, Some("horizon"))
    );
    let kinds: Vec<(&str, u32)> = log.notes.iter().map(|n| (n.kind.as_str(), n.t)).collect();
    let t = at as u32;
    assert_eq!(
        kinds,
        [
            ("connect", 0),
            ("start", 0),
            ("disconnect", t),
            ("pause", t),
            ("reconnect", t),
            ("resume", t)
        ]
    );
    let reconnect = log.notes.iter().find(|n| n.kind == "reconnect").unwrap();
    assert!(reconnect.extra["paused_ms"].as_f64().unwrap() >= 250.0);
    let end = log.end.unwrap();
    assert_eq!(end.extra["disconnects"], 1);
}

#[tokio::test]
async fn past_the_grace_period_the_game_ends_with_the_reason_logged() {
    let mut cfg = config("expire", 1000, 10);
    cfg.net.reconnect_grace_ms = 150;
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let (token, mut ws, welcome) = join(srv.addr).await;
    start_game(&mut ws).await;
    for _ in 0..3 {
        next_of(&mut ws, "state").await;
    }
    drop(ws);
    tokio::time::sleep(Duration::from_millis(600)).await;

    let mut ws = client::connect(srv.addr, &token).await.unwrap();
    let end = next(&mut ws).await;
    assert_eq!(
        (end["type"].as_str(), end["reason"].as_str()),
        (Some("end"), Some("disconnect_timeout"))
    );
    srv.stop().await.unwrap();
    let (log, s) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert_eq!(s.end_reason.map(|r| r.as_str()), Some("disconnect_timeout"));
    assert!(s.steps >= 3 && s.steps < 1000);
    assert!(log.notes.iter().any(|n| n.kind == "disconnect"));
}

#[tokio::test]
async fn a_second_socket_with_the_same_token_takes_over() {
    let srv = start(config("takeover", 1000, 10)).await;
    let (token, mut first, welcome) = join(srv.addr).await;
    let mut second = client::connect(srv.addr, &token).await.unwrap();
    let w2 = next_of(&mut second, "welcome").await;
    assert_eq!(w2["game_id"], welcome["game_id"]);
    // The first socket is closed by the server with code 4002.
    let closed = tokio::time::timeout(LIMIT, async {
        loop {
            match first.next().await {
                Some(Ok(Message::Close(Some(f)))) => return Some(u16::from(f.code)),
                Some(Ok(_)) => continue,
                _ => return None,
            }
        }
    })
    .await
    .unwrap();
    assert_eq!(closed, Some(4002));
    srv.stop().await.unwrap();
}

#[tokio::test]
async fn a_silent_socket_is_closed_after_the_idle_timeout() {
    let mut cfg = config("idle", 1000, 10);
    cfg.net.ping_interval_ms = 50;
    cfg.net.idle_timeout_ms = 200;
    let srv = start(cfg).await;
    let (_, mut ws, _) = join(srv.addr).await;
    let t0 = Instant::now();
    // Read everything, answer nothing.
    let code = tokio::time::timeout(LIMIT, async {
        loop {
            match ws.next().await {
                Some(Ok(Message::Close(Some(f)))) => return Some(u16::from(f.code)),
                Some(Ok(_)) => continue,
                _ => return None,
            }
        }
    })
    .await
    .unwrap();
    assert_eq!(code, Some(4000));
    assert!(
        t0.elapsed() >= Duration::from_millis(200),
        "{:?}",
        t0.elapsed()
    );
    srv.stop().await.unwrap();
}

#[tokio::test]
async fn a_player_who_never_starts_does_not_hold_the_game() {
    let mut cfg = config("never-start", 1000, 10);
    cfg.net.start_timeout_ms = 200;
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let (_token, mut ws, welcome) = join(srv.addr).await;
    // Connected, answering pings, but never sending `start`.
    let end = next_of(&mut ws, "end").await;
    assert_eq!(end["reason"], "start_timeout");
    srv.stop().await.unwrap();
    let (_log, s) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert_eq!(
        (s.steps, s.end_reason.map(|r| r.as_str())),
        (0, Some("start_timeout"))
    );
}

#[tokio::test]
async fn a_started_game_is_not_ended_by_the_start_timeout() {
    let mut cfg = config("started-in-time", 30, 10);
    cfg.net.start_timeout_ms = 100;
    let srv = start(cfg).await;
    let (_token, mut ws, _welcome) = join(srv.addr).await;
    start_game(&mut ws).await;
    let (_states, end) = play_to_end(&mut ws, 100).await;
    assert_eq!(end["reason"], "horizon");
    srv.stop().await.unwrap();
}
