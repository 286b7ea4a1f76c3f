//! Games of two people (`[game] humans = [0, 1]`, no robot): consecutive sessions are seated at one
//! game, each with their own token, socket and log fields; the game waits for both `start`s, pauses
//! while either is away, resumes when they are back, and past the grace ends naming who left.

use crate::common;

use common::*;
use loadkit::client::{self, Socket};
use serde_json::{json, Value};
use sessionlog::input::keys_of;
use std::time::Duration;

fn two_people(name: &str, horizon: u32, grace_ms: u64) -> server::ServerConfig {
    let mut cfg = config(name, horizon, 10);
    cfg.game.humans = vec![0, 1];
    cfg.game.robots = vec![];
    cfg.net.reconnect_grace_ms = grace_ms;
    cfg
}

/// Both people joined: (token, socket, welcome) each, in seat order.
async fn pair(addr: std::net::SocketAddr) -> [(String, Socket, Value); 2] {
    let a = join(addr).await;
    let b = join(addr).await;
    [a, b]
}

/// The next `partner` message, skipping everything else.
async fn partner(ws: &mut Socket) -> Value {
    next_of(ws, "partner").await
}

#[tokio::test]
async fn two_sessions_share_one_game_and_each_one_keys_are_logged_under_their_seat() {
    let cfg = two_people("pair", 30, 10_000);
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let [(_, mut a, wa), (_, mut b, wb)] = pair(srv.addr).await;
    assert_eq!(wa["game_id"], wb["game_id"]);
    assert_eq!(
        (wa["player"].as_u64(), wb["player"].as_u64()),
        (Some(0), Some(1))
    );
    assert_eq!(
        wb["people"],
        json!([{"player": 0, "connected": true}, {"player": 1, "connected": true}])
    );
    // The first person hears that the second arrived.
    assert_eq!(partner(&mut a).await["connected"], true);

    // One `start` is not enough: no state comes until both are ready.
    start_game(&mut a).await;
    let early = tokio::time::timeout(Duration::from_millis(150), next_of(&mut a, "state")).await;
    assert!(early.is_err(), "the game ticked before both were ready");
    start_game(&mut b).await;
    let game_id = wa["game_id"].as_str().unwrap().to_string();
    let (ra, rb) = tokio::join!(play_to_end(&mut a, 0), play_to_end(&mut b, 100));
    assert_eq!(
        (ra.1["reason"].as_str(), rb.1["reason"].as_str()),
        (Some("horizon"), Some("horizon"))
    );
    // Each person's states acknowledge only their own keys.
    let acks = |states: &[Value]| -> Vec<u64> {
        states
            .iter()
            .filter_map(|s| s["ack_seq"].as_u64())
            .collect()
    };
    assert!(acks(&ra.0).iter().all(|&s| s < 100), "{:?}", acks(&ra.0));
    assert!(acks(&rb.0).iter().all(|&s| s > 100), "{:?}", acks(&rb.0));
    srv.stop().await.unwrap();

    let (log, summary) = verified_log(&data, &game_id);
    assert_eq!(summary.steps, 30);
    assert_eq!(log.header.agents, ["human", "human"]);
    assert_eq!(log.header.meta["humans"], json!([0, 1]));
    let mut seen = [0usize; 2];
    for step in &log.steps {
        let keys = keys_of(&step.extra, 0).expect("the keys read back");
        for (player, k) in keys {
            // Seat 0 sent seqs from 1, seat 1 from 101: every logged key is under its sender's seat.
            assert_eq!(k.seq > 100, player == 1, "{k:?} under player {player}");
            seen[player] += 1;
        }
    }
    assert!(
        seen[0] > 10 && seen[1] > 10,
        "keys logged per seat: {seen:?}"
    );
    let readies: Vec<_> = log.notes.iter().filter(|n| n.kind == "ready").collect();
    assert_eq!(readies.len(), 2);
}

#[tokio::test]
async fn either_person_can_reconnect_and_the_game_resumes_for_both() {
    let cfg = two_people("pair-reconnect", 2000, 10_000);
    let srv = start(cfg).await;
    let [(ta, mut a, _), (tb, mut b, _)] = pair(srv.addr).await;
    partner(&mut a).await;
    start_game(&mut a).await;
    start_game(&mut b).await;
    next_of(&mut a, "state").await;
    next_of(&mut b, "state").await;
    let tokens = [ta, tb];
    let mut socks = [a, b];
    for leaver in [1, 0] {
        let stayer = 1 - leaver;
        let _ = socks[leaver].close(None).await;
        let gone = partner(&mut socks[stayer]).await;
        assert_eq!(gone["connected"], false, "{gone}");
        assert_eq!(
            (gone["player"].as_u64(), gone["grace_ms"].as_u64()),
            (Some(leaver as u64), Some(10_000))
        );
        let mut back = client::connect(srv.addr, &tokens[leaver]).await.unwrap();
        let welcome = next_of(&mut back, "welcome").await;
        assert_eq!(
            (welcome["started"].as_bool(), welcome["player"].as_u64()),
            (Some(true), Some(leaver as u64))
        );
        assert_eq!(partner(&mut socks[stayer]).await["connected"], true);
        assert_eq!(
            next_of(&mut socks[stayer], "resumed").await["reason"],
            "reconnected"
        );
        assert_eq!(next_of(&mut back, "resumed").await["reason"], "reconnected");
        next_of(&mut back, "state").await;
        socks[leaver] = back;
    }
    srv.stop().await.unwrap();
}

#[tokio::test]
async fn past_the_grace_the_game_ends_naming_who_left_and_the_other_is_told() {
    let cfg = two_people("pair-left", 2000, 150);
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let [(_, mut a, wa), (tb, mut b, _)] = pair(srv.addr).await;
    partner(&mut a).await;
    start_game(&mut a).await;
    start_game(&mut b).await;
    next_of(&mut b, "state").await;
    drop(b);
    assert_eq!(partner(&mut a).await["connected"], false);
    let end = next_of(&mut a, "end").await;
    assert_eq!(end["reason"], "partner_left", "{end}");
    assert_eq!(end["left"], json!([1]));
    // The one who left, coming back late, hears it was their connection.
    let mut late = client::connect(srv.addr, &tb).await.unwrap();
    let theirs = next(&mut late).await;
    assert_eq!(theirs["reason"], "disconnect_timeout", "{theirs}");
    srv.stop().await.unwrap();

    let (log, summary) = verified_log(&data, wa["game_id"].as_str().unwrap());
    assert_eq!(
        summary.end_reason.map(|r| r.as_str()),
        Some("disconnect_timeout")
    );
    assert_eq!(log.end.unwrap().extra["left"], json!([1]));
    let gone = log.notes.iter().find(|n| n.kind == "disconnect").unwrap();
    assert_eq!(gone.extra["player"], 1);
}

#[test]
fn bad_person_seats_are_refused_naming_the_key() {
    let refused = |f: &dyn Fn(&mut server::ServerConfig)| {
        let mut cfg = two_people("pair-bad", 10, 1000);
        f(&mut cfg);
        server::GameSpec::from_config(&cfg)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = refused(&|c| c.game.humans = vec![1, 1]);
    assert!(
        e.starts_with("game.humans") && e.contains("ascending"),
        "{e}"
    );
    let e = refused(&|c| c.game.humans = vec![0, 2]);
    assert!(
        e.starts_with("game.humans") && e.contains("2 players"),
        "{e}"
    );
    let e = refused(&|c| c.game.human = 1);
    assert!(
        e.starts_with("game.humans") && e.contains("not both"),
        "{e}"
    );
    let e = refused(&|c| c.game.robots = vec!["greedy".into()]);
    assert!(e.starts_with("game.robots"), "{e}");
    // The old single `human` key still works.
    let mut one = config("pair-one", 10, 10);
    one.game.human = 1;
    assert_eq!(server::GameSpec::from_config(&one).unwrap().humans, [1]);
}
