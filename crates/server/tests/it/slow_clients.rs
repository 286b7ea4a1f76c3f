//! Idle and slow clients cannot hold the server: sockets that never send a whole request head are
//! closed after `net.header_read_timeout_ms`, one address gets at most
//! `net.max_connections_per_ip` connections and `net.request_burst` requests at once, and
//! `/healthz` keeps answering throughout.

use crate::common;

use common::*;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Waits until the server closes `s` (EOF or reset); `false` if it is still open after `limit`.
async fn closed_within(s: &mut TcpStream, limit: Duration) -> bool {
    let mut buf = [0u8; 512];
    let deadline = Instant::now() + limit;
    loop {
        match tokio::time::timeout_at(deadline.into(), s.read(&mut buf)).await {
            Err(_) => return false,
            Ok(Ok(0)) | Ok(Err(_)) => return true,
            Ok(Ok(_)) => continue, // e.g. a 408 before the close
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_and_slow_header_sockets_are_closed_and_health_stays_up() {
    let mut cfg = config("slow", 30, 20);
    cfg.net.header_read_timeout_ms = 600;
    let srv = start(cfg).await;
    let addr = srv.addr;
    let mut idle = Vec::new();
    for _ in 0..60 {
        idle.push(TcpStream::connect(addr).await.unwrap());
    }
    // Slow headers: one byte every 150 ms, never a whole head.
    let mut slow = Vec::new();
    for _ in 0..60 {
        let mut s = TcpStream::connect(addr).await.unwrap();
        s.write_all(b"G").await.unwrap();
        slow.push(s);
    }
    let dripper = tokio::spawn(async move {
        for _ in 0..20 {
            tokio::time::sleep(Duration::from_millis(150)).await;
            for s in slow.iter_mut() {
                let _ = s.write_all(b"E").await;
            }
        }
        slow
    });
    // Health answers meanwhile.
    let h = loadkit::client::get_json(addr, "/healthz").await.unwrap();
    assert_eq!(h["status"], "ok");
    let t = Instant::now();
    for (i, s) in idle.iter_mut().enumerate() {
        assert!(
            closed_within(s, Duration::from_secs(3)).await,
            "idle socket {i} still open after {:?}",
            t.elapsed()
        );
    }
    let mut slow = dripper.await.unwrap();
    for (i, s) in slow.iter_mut().enumerate() {
        assert!(
            closed_within(s, Duration::from_millis(500)).await,
            "slow-header socket {i} still open after {:?}",
            t.elapsed()
        );
    }
    let h = loadkit::client::get_json(addr, "/healthz").await.unwrap();
    assert_eq!(h["status"], "ok");
    // A game over a websocket lasts longer than the header timeout: only request heads are timed.
    plays_after_waiting(addr, Duration::from_millis(800)).await;
    srv.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_address_gets_a_bounded_share() {
    let mut cfg = config("per-ip", 30, 20);
    cfg.net.max_connections_per_ip = 20;
    cfg.net.header_read_timeout_ms = 1000;
    cfg.net.request_burst = 30;
    cfg.net.requests_per_ip_per_s = 1;
    let srv = start(cfg).await;
    let addr = srv.addr;
    let mut held = Vec::new();
    for _ in 0..20 {
        held.push(TcpStream::connect(addr).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(100)).await;
    let mut extra = TcpStream::connect(addr).await.unwrap();
    assert!(
        closed_within(&mut extra, Duration::from_millis(500)).await,
        "a 21st connection from one address was kept"
    );
    drop(held);
    tokio::time::sleep(Duration::from_millis(100)).await;
    // Requests: a burst of 30, then 429.
    let mut statuses = Vec::new();
    for _ in 0..32 {
        let (status, _) = loadkit::client::http(addr, "GET", "/healthz", "")
            .await
            .unwrap();
        statuses.push(status);
    }
    assert!(statuses[..29].iter().all(|s| *s == 200), "{statuses:?}");
    assert_eq!(statuses[31], 429, "{statuses:?}");
    srv.stop().await.unwrap();
}
