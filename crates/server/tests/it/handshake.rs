//! The handshake deadline (`net.handshake_timeout_ms`): a connection gets this long from `accept`
//! to its first whole request head, however it spaces its bytes, while the header-read timeout alone would
//! let a slow sender keep the socket for `header_read_timeout_ms` per head. A connection that has
//! sent its first request (a keep-alive client, a websocket) is not cut by it.

use crate::common;

use common::*;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Reads until EOF or reset; `None` if the socket is still open after `limit`.
async fn closed_after(s: &mut TcpStream, limit: Duration) -> Option<Duration> {
    let t = Instant::now();
    let mut buf = [0u8; 512];
    loop {
        match tokio::time::timeout(limit.saturating_sub(t.elapsed()), s.read(&mut buf)).await {
            Err(_) => return None,
            Ok(Ok(0)) | Ok(Err(_)) => return Some(t.elapsed()),
            Ok(Ok(_)) => continue,
        }
    }
}

/// One `GET /healthz` on an open keep-alive socket; the status line.
async fn healthz(s: &mut TcpStream) -> String {
    s.write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\n\r\n")
        .await
        .unwrap();
    let mut buf = vec![0u8; 4096];
    let n = tokio::time::timeout(Duration::from_secs(3), s.read(&mut buf))
        .await
        .expect("an answer")
        .unwrap();
    String::from_utf8_lossy(&buf[..n])
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_first_request_is_cut_at_the_deadline_not_the_header_timeout() {
    let mut cfg = config("handshake", 30, 20);
    cfg.net.header_read_timeout_ms = 20_000;
    cfg.net.handshake_timeout_ms = 500;
    let srv = start(cfg).await;
    let addr = srv.addr;

    // A byte every 100 ms: never idle, never a whole head.
    let mut slow = TcpStream::connect(addr).await.unwrap();
    let drip = tokio::spawn(async move {
        let t = Instant::now();
        for b in b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-pad: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa" {
            if slow.write_all(&[*b]).await.is_err() {
                return t.elapsed();
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        panic!("the slow sender was never cut off ({:?})", t.elapsed());
    });
    let cut = tokio::time::timeout(Duration::from_secs(6), drip)
        .await
        .expect("cut off within 6 s")
        .unwrap();
    assert!(
        cut >= Duration::from_millis(400) && cut < Duration::from_secs(3),
        "cut off after {cut:?} (deadline 500 ms, header timeout 20 s)"
    );

    // A silent socket is closed at the deadline too.
    let mut idle = TcpStream::connect(addr).await.unwrap();
    let after = closed_after(&mut idle, Duration::from_secs(5)).await;
    assert!(
        after.is_some_and(|d| d < Duration::from_secs(3)),
        "idle socket closed after {after:?}"
    );

    // Once answered, a keep-alive connection outlives the deadline.
    let mut keep = TcpStream::connect(addr).await.unwrap();
    assert!(healthz(&mut keep).await.starts_with("HTTP/1.1 200"));
    tokio::time::sleep(Duration::from_millis(900)).await;
    assert!(healthz(&mut keep).await.starts_with("HTTP/1.1 200"));

    // So does a websocket: the game is played long after the deadline.
    plays_after_waiting(addr, Duration::from_millis(800)).await;
    srv.stop().await.unwrap();
}
