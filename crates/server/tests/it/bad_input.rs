//! Bad client input gets an `error` message and the game goes on; bad tokens and requests are refused.

use crate::common;

use common::*;
use futures_util::{SinkExt, StreamExt};
use loadkit::client;
use serde_json::json;
use tokio_tungstenite::tungstenite::Message;

#[tokio::test]
async fn bad_messages_get_errors_and_the_game_goes_on() {
    let cfg = config("bad", 30, 10);
    let data = cfg.server.data.clone();
    let srv = start(cfg).await;
    let (_, mut ws, welcome) = join(srv.addr).await;

    let oversized = format!(r#"{{"type":"ping","v":1,"id":"{}"}}"#, "x".repeat(5000));
    let cases = [
        ("not json at all".to_string(), "bad_json"),
        (r#"{"type":"jump","v":1}"#.to_string(), "unknown_type"),
        (r#"{"type":"start"}"#.to_string(), "bad_version"),
        (oversized, "too_large"),
        (
            r#"{"type":"action","v":1,"seq":1,"action":[2,0],"client_time":0}"#.to_string(),
            "bad_action",
        ),
        (
            r#"{"type":"action","v":1,"seq":1,"action":"dance","client_time":0}"#.to_string(),
            "bad_action",
        ),
        (
            r#"{"type":"action","v":1,"action":[0,1],"client_time":0}"#.to_string(),
            "bad_action",
        ),
    ];
    for (text, code) in &cases {
        ws.send(Message::Text(text.clone().into())).await.unwrap();
        let e = next_of(&mut ws, "error").await;
        assert_eq!(e["code"], *code, "{text:.60}: {e}");
        assert!(!e["message"].as_str().unwrap().is_empty());
    }
    ws.send(Message::Binary(vec![1, 2, 3].into()))
        .await
        .unwrap();
    assert_eq!(next_of(&mut ws, "error").await["code"], "binary");

    // Sequence numbers must increase.
    start_game(&mut ws).await;
    act(&mut ws, 5, json!([0, 1])).await;
    act(&mut ws, 5, json!([0, 1])).await;
    assert_eq!(next_of(&mut ws, "error").await["code"], "bad_seq");

    // Still the same game, and it plays to its end.
    let (states, end) = play_to_end(&mut ws, 10).await;
    assert_eq!(end["reason"], "horizon");
    assert!(!states.is_empty());
    let m = client::get_json(srv.addr, "/metrics").await.unwrap();
    assert!(m["bad_messages"].as_u64().unwrap() >= cases.len() as u64 + 2);
    srv.stop().await.unwrap();
    let (_, s) = verified_log(&data, welcome["game_id"].as_str().unwrap());
    assert_eq!(s.steps, 30);
}

#[tokio::test]
async fn a_frame_beyond_the_transport_limit_closes_the_socket_but_not_the_game() {
    let srv = start(config("huge", 1000, 10)).await;
    let (token, mut ws, welcome) = join(srv.addr).await;
    let huge = "x".repeat(100_000);
    // The client may already see the close while still sending; either way the server must close.
    let _ = ws.send(Message::Text(huge.into())).await;
    let code = tokio::time::timeout(LIMIT, async {
        loop {
            match ws.next().await {
                Some(Ok(Message::Close(f))) => return f.map(|f| u16::from(f.code)),
                Some(Ok(_)) => continue,
                _ => return None,
            }
        }
    })
    .await
    .unwrap();
    assert_eq!(code, Some(1009));
    let mut ws = client::connect(srv.addr, &token).await.unwrap();
    let again = next_of(&mut ws, "welcome").await;
    assert_eq!(again["game_id"], welcome["game_id"]);
    srv.stop().await.unwrap();
}

#[tokio::test]
async fn bad_tokens_and_bad_requests_are_refused() {
    let srv = start(config("token", 10, 10)).await;
    for token in ["", "nope", "../../etc/passwd", &"0".repeat(32)] {
        let mut ws = client::connect(srv.addr, token).await.unwrap();
        let e = next(&mut ws).await;
        assert_eq!(
            (e["type"].as_str(), e["code"].as_str()),
            (Some("error"), Some("bad_token")),
            "{token}"
        );
    }
    let (status, body) = client::http(srv.addr, "POST", "/api/session", "{not json")
        .await
        .unwrap();
    assert_eq!(status, 400, "{body}");
    let (status, _) = client::http(srv.addr, "POST", "/api/session", r#"{"participant": 42}"#)
        .await
        .unwrap();
    assert_eq!(status, 400);
    let big = format!(r#"{{"participant": "{}"}}"#, "p".repeat(10_000));
    let (status, _) = client::http(srv.addr, "POST", "/api/session", &big)
        .await
        .unwrap();
    assert_eq!(status, 413);
    srv.stop().await.unwrap();
}

#[test]
fn bad_game_configs_name_the_field() {
    let mut c = config("cfg", 10, 10);
    c.game.robots = vec!["nobody".into()];
    let e = server::GameSpec::from_config(&c).unwrap_err().to_string();
    assert!(e.starts_with("game.robots") && e.contains("nobody"), "{e}");
    c.game.robots = vec!["random".into(), "random".into()];
    let e = server::GameSpec::from_config(&c).unwrap_err().to_string();
    assert!(e.starts_with("game.robots"), "{e}");
    c.game.robots = vec!["random".into()];
    c.game.human = 2;
    let e = server::GameSpec::from_config(&c).unwrap_err().to_string();
    assert!(e.starts_with("game.human"), "{e}");
    c.game.human = 0;
    c.game.layout = "no_such_kitchen".into();
    let e = server::GameSpec::from_config(&c).unwrap_err().to_string();
    assert!(
        e.starts_with("game.layout") && e.contains("no_such_kitchen"),
        "{e}"
    );
}

#[test]
fn the_built_in_default_is_playable() {
    let spec =
        server::GameSpec::from_config(&server::ServerConfig::default()).expect("default spec");
    assert_eq!(spec.robots, ["expert"]);
    assert_eq!((spec.horizon, spec.tick.as_millis()), (400, 150));
}
