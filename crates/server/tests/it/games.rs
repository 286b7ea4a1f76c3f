//! Whole games over real websockets: the protocol's happy path, many games at once, shutdown, logs.

use crate::common;

use common::*;
use loadkit::client;
use serde_json::Value;

#[tokio::test]
async fn a_whole_game_is_played_and_its_log_verifies() {
    let mut cfg = config("whole", 20, 10);
    cfg.net.ping_interval_ms = 20;
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let (token, mut ws, welcome) = join(srv.addr).await;

    assert_eq!(welcome["v"], 1);
    assert_eq!(welcome["token"], token.as_str());
    assert_eq!(welcome["player"], 0);
    assert_eq!(welcome["horizon"], 20);
    assert_eq!(welcome["tick_ms"], 10);
    assert_eq!(welcome["tick"], 0);
    assert_eq!(welcome["started"], false);
    assert_eq!(welcome["layout"]["name"], "cramped_room");
    let grid: Vec<&str> = welcome["layout"]["grid"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert_eq!(
        grid.len(),
        welcome["layout"]["height"].as_u64().unwrap() as usize
    );
    assert!(
        grid.concat().contains('1') && grid.concat().contains('2'),
        "{grid:?}"
    );
    assert_eq!(welcome["state"]["timestep"], 0);

    start_game(&mut ws).await;
    let (states, end) = play_to_end(&mut ws, 0).await;
    assert_eq!(end["reason"], "horizon");
    assert_eq!(end["steps"], 20);
    // One state per tick, numbered 1..=20, none skipped, none repeated.
    let ticks: Vec<u64> = states.iter().map(|s| s["tick"].as_u64().unwrap()).collect();
    assert_eq!(ticks, (1..=20).collect::<Vec<_>>());
    let last = states.last().unwrap();
    assert_eq!(last["steps_left"], 0);
    assert_eq!(last["state"]["timestep"], 20);
    assert!(last["server_time"].as_f64().unwrap() > 1.6e12);
    assert_eq!(last["sparse"].as_array().unwrap().len(), 2);
    // Keys were sent after every state, so some tick must have applied one.
    assert!(states.iter().any(|s| s["ack_seq"].is_u64()));

    srv.stop().await.unwrap();
    let (log, summary) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert!(summary.complete());
    assert_eq!(summary.steps, 20);
    assert_eq!(summary.end_reason.map(|r| r.as_str()), Some("horizon"));
    assert_eq!(
        log.header.agents,
        vec!["human".to_string(), "random".to_string()]
    );
    assert_eq!(log.header.seed, Some(7));
    assert_eq!(log.header.meta["participant"], "tester");
    assert_eq!(log.header.meta["game_id"], welcome["game_id"]);
    // Key timestamps and sequence numbers are in the step records.
    let keyed: Vec<&Value> = log
        .steps
        .iter()
        .filter_map(|s| s.extra.get("key"))
        .collect();
    assert!(!keyed.is_empty());
    for k in &keyed {
        assert!(
            k["seq"].is_u64() && k["client_time"].is_f64() && k["recv_ms"].is_f64(),
            "{k}"
        );
    }
    assert!(log
        .steps
        .iter()
        .all(|s| s.extra.contains_key("late_ms") && s.extra.contains_key("wall_ms")));
    // The server pinged every 20 ms and the player answered: round-trip times are logged.
    let rtts: Vec<f64> = log
        .steps
        .iter()
        .filter_map(|s| s.extra.get("rtt_ms"))
        .flat_map(|v| v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    assert!(
        !rtts.is_empty() && rtts.iter().all(|&r| (0.0..20_000.0).contains(&r)),
        "{rtts:?}"
    );
    let kinds: Vec<&str> = log.notes.iter().map(|n| n.kind.as_str()).collect();
    assert_eq!(kinds, ["connect", "start"]);
}

#[tokio::test]
async fn many_games_run_at_once_each_with_its_own_log() {
    let cfg = config("many", 15, 10);
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let addr = srv.addr;
    let players: Vec<_> = (0..8)
        .map(|_| {
            tokio::spawn(async move {
                let (_, mut ws, welcome) = join(addr).await;
                start_game(&mut ws).await;
                let (states, end) = play_to_end(&mut ws, 0).await;
                (
                    welcome["game_id"].as_str().unwrap().to_string(),
                    states.len(),
                    end,
                )
            })
        })
        .collect();
    let mut ids = Vec::new();
    for p in players {
        let (id, n, end) = p.await.unwrap();
        assert_eq!((n, end["reason"].as_str()), (15, Some("horizon")));
        ids.push(id);
    }
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), 8, "{ids:?}");
    let metrics = client::get_json(addr, "/metrics").await.unwrap();
    assert_eq!(metrics["games_ended"], 8);
    assert!(metrics["tick_lateness"]["count"].as_u64().unwrap() >= 8 * 15);
    srv.stop().await.unwrap();
    for id in ids {
        let (_, s) = verified_log(&data, &id);
        assert_eq!((s.steps, s.complete()), (15, true));
    }
}

#[tokio::test]
async fn shutdown_ends_running_games_and_flushes_their_logs() {
    let cfg = config("shutdown", 100_000, 10);
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let (_, mut ws, welcome) = join(srv.addr).await;
    start_game(&mut ws).await;
    for _ in 0..5 {
        next_of(&mut ws, "state").await;
    }
    let app = srv.app.clone();
    let stopping = tokio::spawn(srv.stop());
    let end = next_of(&mut ws, "end").await;
    assert_eq!(end["reason"], "shutdown");
    stopping.await.unwrap().unwrap();
    assert_eq!(app.registry.active_games(), 0);
    let (log, s) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert_eq!(s.end_reason.map(|r| r.as_str()), Some("shutdown"));
    assert!(s.steps >= 5 && s.steps < 100_000);
    assert_eq!(log.end.unwrap().steps, s.steps);
}

#[tokio::test]
async fn health_metrics_and_the_web_client_are_served() {
    let srv = start(config("http", 10, 10)).await;
    let h = client::get_json(srv.addr, "/healthz").await.unwrap();
    assert_eq!(h["status"], "ok");
    let m = client::get_json(srv.addr, "/metrics").await.unwrap();
    assert!(
        m["games_active"].is_u64() && m["tick_lateness"]["buckets"].is_array(),
        "{m}"
    );
    if cfg!(target_os = "linux") {
        assert!(m["rss_kb"].as_u64().unwrap() > 0);
    }
    // The test runs in crates/server, where there is no ./web: the embedded copy is served.
    let (status, body) = client::http(srv.addr, "GET", "/", "").await.unwrap();
    let index = std::fs::read_to_string(testdata::repo_root().join("web/index.html")).unwrap();
    assert_eq!((status, body), (200, index));
    let (status, _) = client::http(srv.addr, "GET", "/no/such/file.js", "")
        .await
        .unwrap();
    assert_eq!(status, 404);
    srv.stop().await.unwrap();
}

#[tokio::test]
async fn a_web_directory_on_disk_is_served() {
    let mut cfg = config("webdir", 10, 10);
    let web = cfg.server.data.join("web");
    std::fs::create_dir_all(&web).unwrap();
    std::fs::write(web.join("index.html"), "<p>disk copy</p>").unwrap();
    cfg.server.web = Some(web);
    let srv = start(cfg).await;
    let (status, body) = client::http(srv.addr, "GET", "/", "").await.unwrap();
    assert_eq!((status, body.as_str()), (200, "<p>disk copy</p>"));
    srv.stop().await.unwrap();
}
