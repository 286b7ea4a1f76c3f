//! The protocol's edges: `welcome` is always the first message, transport violations close with the
//! code that says why (1007, 1002), and dangerous layouts are refused at start.

use crate::common;

use common::*;
use futures_util::{SinkExt, StreamExt};
use loadkit::client;
use serde_json::json;
use tokio_tungstenite::tungstenite::protocol::frame::coding::{Control, Data, OpCode};
use tokio_tungstenite::tungstenite::protocol::frame::{Frame, FrameHeader};
use tokio_tungstenite::tungstenite::Message;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn welcome_comes_first_even_when_the_client_pings_at_once() {
    let mut cfg = config("welcome-first", 30, 20);
    cfg.server.max_games = 64;
    let srv = start(cfg).await;
    for trial in 0..30 {
        let token = client::new_session(srv.addr, None).await.unwrap();
        let mut ws = client::connect(srv.addr, &token).await.unwrap();
        let ping = json!({"type": "ping", "v": 1, "id": trial, "client_time": 1});
        client::send(&mut ws, &ping).await.unwrap();
        let first = next(&mut ws).await;
        assert_eq!(first["type"], "welcome", "trial {trial}: {first}");
        let second = next(&mut ws).await;
        assert_eq!(second["type"], "pong", "trial {trial}: {second}");
        assert_eq!(second["id"], trial);
    }
    srv.stop().await.unwrap();
}

/// A final frame with this opcode and payload, built by hand (the library refuses to build bad ones).
fn raw(opcode: OpCode, payload: &[u8]) -> Frame {
    let header = FrameHeader {
        opcode,
        ..FrameHeader::default()
    };
    Frame::from_payload(header, payload.to_vec().into())
}

/// Sends `frame` after the welcome and returns the close code the server answers with.
async fn close_code_after(addr: std::net::SocketAddr, frame: Frame) -> Option<u16> {
    let token = client::new_session(addr, None).await.unwrap();
    let mut ws = client::connect(addr, &token).await.unwrap();
    assert_eq!(next(&mut ws).await["type"], "welcome");
    ws.send(Message::Frame(frame)).await.unwrap();
    loop {
        match tokio::time::timeout(LIMIT, ws.next())
            .await
            .expect("an answer")
        {
            Some(Ok(Message::Close(Some(c)))) => return Some(c.code.into()),
            Some(Ok(Message::Close(None))) => return Some(1005),
            Some(Ok(_)) => continue,
            Some(Err(_)) | None => return None, // dropped without a close frame
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn transport_violations_close_with_the_code_that_says_why() {
    let srv = start(config("violations", 30, 20)).await;
    let bad_utf8 = raw(OpCode::Data(Data::Text), &[b'{', 0xff, 0xfe, b'}']);
    assert_eq!(close_code_after(srv.addr, bad_utf8).await, Some(1007));
    let reserved = raw(OpCode::Data(Data::Reserved(3)), &[1, 2, 3]);
    assert_eq!(close_code_after(srv.addr, reserved).await, Some(1002));
    // Close code 999 may not be sent: the answer is 1002.
    let bad_close = raw(OpCode::Control(Control::Close), &[0x03, 0xe7]);
    assert_eq!(close_code_after(srv.addr, bad_close).await, Some(1002));
    // A good close code is echoed.
    let good_close = raw(OpCode::Control(Control::Close), &[0x03, 0xe8]);
    assert_eq!(close_code_after(srv.addr, good_close).await, Some(1000));
    // The server is still fine.
    let (_, mut ws, _) = join(srv.addr).await;
    start_game(&mut ws).await;
    let (_, end) = play_to_end(&mut ws, 0).await;
    assert_eq!(end["reason"], "horizon");
    srv.stop().await.unwrap();
}

#[tokio::test]
async fn a_layout_over_the_size_bound_is_refused_at_start() {
    let mut cfg = config("big-layout", 30, 20);
    let path = cfg.server.data.join("huge.layout");
    let mut rows = Vec::new();
    let (w, h) = (40usize, 40usize);
    for y in 0..h {
        rows.push(
            (0..w)
                .map(|x| match (x, y) {
                    (1, 0) => 'P',
                    (2, 0) => 'O',
                    (3, 0) => 'D',
                    (4, 0) => 'S',
                    (1, 1) => '1',
                    (2, 1) => '2',
                    _ if x == 0 || y == 0 || x == w - 1 || y == h - 1 => 'X',
                    _ => ' ',
                })
                .collect::<String>(),
        );
    }
    let text = format!(
        "{{\"grid\": \"\"\"{}\"\"\", \"start_all_orders\": [{{\"ingredients\": [\"onion\"]}}]}}\n",
        rows.join("\n")
    );
    std::fs::write(&path, text).unwrap();
    cfg.game.layout = path.display().to_string();
    let t = std::time::Instant::now();
    let e = match server::start_default(cfg).await {
        Ok(_) => panic!("a 40x40 layout was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("game.layout") && e.contains("1600 cells"), "{e}");
    // How soon is a figure; a bound only in the slow run (the refusal comes before any planning).
    println!("a 40x40 layout refused after {:?}", t.elapsed());
    if testdata::slow_enabled() {
        assert!(
            t.elapsed().as_secs() < 2,
            "refused only after {:?}",
            t.elapsed()
        );
    }
}
