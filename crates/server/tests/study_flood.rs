//! Strangers cannot lock participants out: a study server makes no anonymous sessions unless told
//! to, and then from a pool of their own that never takes a participant's place; sessions that
//! never play expire within `net.session_ttl_ms`.

mod study_support;

use serde_json::Value;
use server::client;
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_server_makes_no_anonymous_sessions_by_default() {
    let data = data_dir("flood-off");
    let server = start(&data).await;
    let addr = server.server.addr;
    for _ in 0..50 {
        let (status, body) = client::http(addr, "POST", "/api/session", "")
            .await
            .unwrap();
        assert_eq!(status, 404, "{body}");
        assert!(body.contains("plain_games_in_study"), "{body}");
    }
    let mut b = Browser::new(addr);
    arrive(&mut b, "p1").await;
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    assert!(p["token"].is_string());
    server.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_open_pool_does_not_keep_participants_out() {
    let data = data_dir("flood-on");
    let mut cfg = server_config(&data);
    cfg.server.plain_games_in_study = true;
    cfg.server.max_games = 8; // open pool: 2 games, 64 sessions
    cfg.net.session_ttl_ms = 1000;
    let study = study::Config::parse("t.toml", &study_toml(1, 20, 20)).unwrap();
    let server = server::study::start_study(cfg, study).await.unwrap();
    let addr = server.server.addr;
    // Fill the open pool: sessions until refused, and games that never start.
    let mut tokens = Vec::new();
    loop {
        match client::new_session(addr, None).await {
            Ok(t) => tokens.push(t),
            Err(e) => {
                assert!(e.to_string().contains("503"), "{e}");
                break;
            }
        }
        assert!(tokens.len() <= 64, "the open pool has no bound");
    }
    let mut held = Vec::new();
    for t in &tokens[..2] {
        let mut ws = client::connect(addr, t).await.unwrap();
        assert_eq!(
            client::recv(&mut ws).await.unwrap().unwrap()["type"],
            "welcome"
        );
        held.push(ws);
    }
    let mut third = client::connect(addr, &tokens[2]).await.unwrap();
    let m = client::recv(&mut third).await.unwrap().unwrap();
    assert_eq!(m["code"], "server_full", "{m}");

    // A participant still gets in and plays.
    let mut b = Browser::new(addr);
    let mut st = Student::new(3);
    arrive(&mut b, "p1").await;
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let played = play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
    assert_eq!(played.reason, "horizon");

    // Sessions that never played are gone within the TTL (plus the 5 s pruning period).
    let t = std::time::Instant::now();
    loop {
        if client::new_session(addr, None).await.is_ok() {
            break;
        }
        assert!(t.elapsed().as_secs() < 10, "unused sessions never expired");
        tokio::time::sleep(std::time::Duration::from_millis(250)).await;
    }
    drop(held);
    server.stop().await.unwrap();
}
