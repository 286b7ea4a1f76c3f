//! Hostile traffic for load and soak tests: the kinds of client issue 10 showed could take a
//! server down (anonymous session floods, idle and slow-header sockets, fuzzed websocket
//! messages, slow request bodies). `coach loadtest` and the soak test drive the same code, so what the test asserts is
//! what an operator can rerun against a real server. Every random choice takes a seed.

use crate::client;
use futures_util::SinkExt;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::net::SocketAddr;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;

/// What one kind of abuse achieved.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Attempts made (sessions posted, sockets opened, messages sent).
    pub tried: usize,
    /// Attempts the server accepted (a session made, a socket it let open, a message sent).
    pub accepted: usize,
    /// Sockets the server closed before the client let go.
    pub closed_by_server: usize,
}

/// `n` anonymous `POST /api/session`s, one after another; `accepted` counts tokens given.
pub async fn session_flood(addr: SocketAddr, n: usize) -> Outcome {
    let mut out = Outcome {
        tried: n,
        ..Outcome::default()
    };
    for _ in 0..n {
        if client::new_session(addr, None).await.is_ok() {
            out.accepted += 1;
        }
    }
    out
}

/// Whether the server has closed `s` (EOF or reset), without waiting.
async fn is_closed(s: &mut TcpStream) -> bool {
    let mut buf = [0u8; 256];
    loop {
        match tokio::time::timeout(Duration::from_millis(1), s.read(&mut buf)).await {
            Err(_) => return false,
            Ok(Ok(0)) | Ok(Err(_)) => return true,
            Ok(Ok(_)) => continue, // e.g. a 408 before the close
        }
    }
}

/// Opens up to `n` sockets and holds them for `hold`, sending `drip` (if any) every `every`:
/// nothing at all is an idle socket, one byte at a time a slow-header ("slowloris") one.
async fn hold_sockets(
    addr: SocketAddr,
    n: usize,
    hold: Duration,
    drip: Option<(&[u8], Duration)>,
) -> Outcome {
    let mut held = Vec::with_capacity(n);
    for _ in 0..n {
        if let Ok(s) = TcpStream::connect(addr).await {
            held.push(s);
        }
    }
    let mut out = Outcome {
        tried: n,
        accepted: held.len(),
        closed_by_server: 0,
    };
    let end = tokio::time::Instant::now() + hold;
    if let Some((bytes, every)) = drip {
        let mut at = 0;
        while tokio::time::Instant::now() < end {
            for s in held.iter_mut() {
                let _ = s.write_all(&bytes[at % bytes.len()..][..1]).await;
            }
            at += 1;
            tokio::time::sleep(
                every.min(end.saturating_duration_since(tokio::time::Instant::now())),
            )
            .await;
        }
    } else {
        tokio::time::sleep_until(end).await;
    }
    for s in held.iter_mut() {
        if is_closed(s).await {
            out.closed_by_server += 1;
        }
    }
    out
}

/// `n` sockets that connect and send nothing, held for `hold`.
pub async fn idle_sockets(addr: SocketAddr, n: usize, hold: Duration) -> Outcome {
    hold_sockets(addr, n, hold, None).await
}

/// `n` sockets that send a request head one byte every `every`, held for `hold`.
pub async fn slow_headers(addr: SocketAddr, n: usize, every: Duration, hold: Duration) -> Outcome {
    let head: &[u8] = b"GET /healthz HTTP/1.1\r\nHost: slow\r\nX-Pad: ";
    hold_sockets(addr, n, hold, Some((head, every))).await
}

/// `n` sockets that each send a whole `POST path` head with `Content-Length: 2000`, then one byte
/// of the body every `every`, for `hold` (issue 22's drip-feed). `tried` counts the sockets whose
/// head went out (a connection refused at accept is none of them), `closed_by_server` those the
/// server closed, `accepted` those it answered 408 first.
pub async fn slow_bodies(
    addr: SocketAddr,
    path: &str,
    n: usize,
    every: Duration,
    hold: Duration,
) -> Outcome {
    let head = format!(
        "POST {path} HTTP/1.1\r\nHost: slow\r\nContent-Type: application/json\r\n\
         Content-Length: 2000\r\n\r\n{{"
    );
    let mut drips = tokio::task::JoinSet::new();
    for _ in 0..n {
        let Ok(mut s) = TcpStream::connect(addr).await else {
            continue;
        };
        if s.write_all(head.as_bytes()).await.is_err() {
            continue;
        }
        // One task a socket: a byte every `every` for `hold` from its head, reading whatever the
        // server answers.
        let end = tokio::time::Instant::now() + hold;
        drips.spawn(async move {
            let mut got = Vec::new();
            let mut buf = [0u8; 512];
            let mut tick = tokio::time::interval(every);
            let closed = loop {
                tokio::select! {
                    r = s.read(&mut buf) => match r {
                        Ok(0) | Err(_) => break true,
                        Ok(k) => got.extend_from_slice(&buf[..k]),
                    },
                    _ = tick.tick() => { let _ = s.write_all(b" ").await; }
                    _ = tokio::time::sleep_until(end) => break is_closed(&mut s).await,
                }
            };
            (got.starts_with(b"HTTP/1.1 408"), closed)
        });
    }
    let mut out = Outcome {
        tried: drips.len(),
        ..Outcome::default()
    };
    while let Some(r) = drips.join_next().await {
        if let Ok((answered, closed)) = r {
            out.accepted += usize::from(answered);
            out.closed_by_server += usize::from(closed);
        }
    }
    out
}

/// `sockets` websockets (each on a fresh anonymous session) sending `per_socket` random messages:
/// random bytes as binary or text, bad actions, deep brackets. `accepted` counts messages sent.
pub async fn fuzz_messages(
    addr: SocketAddr,
    sockets: usize,
    per_socket: usize,
    seed: u64,
) -> Outcome {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Outcome {
        tried: sockets * per_socket,
        ..Outcome::default()
    };
    for _ in 0..sockets {
        let Ok(token) = client::new_session(addr, None).await else {
            continue;
        };
        let Ok(mut ws) = client::connect(addr, &token).await else {
            continue;
        };
        for _ in 0..per_socket {
            let n = rng.gen_range(0..200);
            let bytes: Vec<u8> = (0..n).map(|_| rng.gen()).collect();
            let msg = match rng.gen_range(0..4) {
                0 => Message::Binary(bytes.into()),
                1 => Message::Text(String::from_utf8_lossy(&bytes).into_owned().into()),
                2 => Message::Text(
                    json!({"type": "action", "v": 1, "seq": rng.gen::<i64>(),
                           "action": [rng.gen_range(-3..3), 9]})
                    .to_string()
                    .into(),
                ),
                _ => Message::Text("[".repeat(n + 1).into()),
            };
            if ws.send(msg).await.is_err() {
                out.closed_by_server += 1;
                break;
            }
            out.accepted += 1;
        }
        let _ = ws.close(None).await;
    }
    out
}
