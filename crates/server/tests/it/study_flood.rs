//! Strangers cannot lock participants out: a study server makes no anonymous sessions unless told
//! to, and then from a pool of their own that never takes a participant's place; sessions that
//! never play expire within `net.session_ttl_ms`.

use crate::study_support;

use loadkit::client;
use serde_json::{json, Value};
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
    let study = study::StudyConfig::parse("t.toml", &study_toml(1, 20, 20)).unwrap();
    let server = server::study_web::start_study(cfg, study).await.unwrap();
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

/// The study with `new_ids_per_ip_per_minute` set to `n`.
fn throttled_study(n: u32) -> study::StudyConfig {
    let text = study_toml(1, 20, 20).replace(
        "new_ids_per_ip_per_minute = 10000",
        &format!("new_ids_per_ip_per_minute = {n}"),
    );
    study::StudyConfig::parse("t.toml", &text).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn enter_is_throttled_per_address_but_returning_participants_are_not() {
    let data = data_dir("enter-throttle");
    let server = server::study_web::start_study(server_config(&data), throttled_study(5))
        .await
        .unwrap();
    let addr = server.server.addr;
    let mut first = Browser::new(addr);
    first
        .ok("POST", "/study/api/enter", json!({"participant": "junk0"}))
        .await;
    for n in 1..5 {
        let mut b = Browser::new(addr);
        b.ok(
            "POST",
            "/study/api/enter",
            json!({"participant": format!("junk{n}")}),
        )
        .await;
    }
    let mut b = Browser::new(addr);
    let r = b
        .call("POST", "/study/api/enter", json!({"participant": "junk5"}))
        .await;
    assert_eq!(r.status, 429, "{}", r.body);
    assert_eq!(r.json()["error"], "throttled", "{}", r.body);
    assert!(
        !data.join("participants/junk5").exists(),
        "a refused id left a record"
    );
    // A participant coming back is not a new id.
    let v = first
        .ok("POST", "/study/api/enter", json!({"participant": "junk0"}))
        .await;
    assert_eq!(v["participant"], "junk0");
    server.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_admin_purges_participants_who_never_played() {
    let data = data_dir("purge");
    let server = start(&data).await;
    let addr = server.server.addr;
    for n in 0..20 {
        let mut b = Browser::new(addr);
        b.ok(
            "POST",
            "/study/api/enter",
            json!({"participant": format!("junk{n}")}),
        )
        .await;
    }
    let mut real = Browser::new(addr);
    arrive(&mut real, "real").await;
    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    // Recent visitors stay (they may be reading the landing page).
    let r = request(addr, "POST", "/admin/api/purge", "{}", &auth).await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["purged"], 0, "{}", r.body);
    let r = request(
        addr,
        "POST",
        "/admin/api/purge",
        r#"{"idle_minutes": 0}"#,
        &auth,
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["purged"], 20, "{}", r.body);
    // Purges are for admins only, and a few a minute server-wide: without the token nothing is
    // spent; the minute's third goes through, the fourth is refused.
    let r = request(addr, "POST", "/admin/api/purge", "{}", &[]).await;
    assert_eq!(r.status, 401, "{}", r.body);
    assert_eq!(server::study_web::admin::PURGES_PER_MINUTE, 3);
    let r = request(addr, "POST", "/admin/api/purge", "{}", &auth).await;
    assert_eq!(r.status, 200, "{}", r.body);
    let r = request(addr, "POST", "/admin/api/purge", "{}", &auth).await;
    assert_eq!(r.status, 429, "{}", r.body);
    assert_eq!(r.json()["error"], "throttled");
    assert!(r.json()["message"].as_str().unwrap().contains("a minute"));
    // A malformed request is refused with a reason, not a panic.
    let r = request(addr, "POST", "/admin/api/purge", r#"{"idle": 1}"#, &auth).await;
    assert!(
        r.status == 400 || r.status == 422,
        "{} {}",
        r.status,
        r.body
    );
    let o = request(addr, "GET", "/admin/api/overview", "", &auth)
        .await
        .json();
    let listed: Vec<&str> = o["participants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["participant"].as_str().unwrap())
        .collect();
    assert_eq!(listed, ["real"], "{o}");
    assert!(!data.join("participants/junk3").exists());
    // The purged id is free again, and the real participant carries on.
    let mut again = Browser::new(addr);
    again
        .ok("POST", "/study/api/enter", json!({"participant": "junk3"}))
        .await;
    let v = real.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "tutorial", "{v}");
    server.stop().await.unwrap();
}
