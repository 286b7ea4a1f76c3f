//! A minimal client for this server, used by `coach loadtest` and the integration tests.
//!
//! Plain HTTP/1.1 over a `TcpStream` (one request per connection) is all the JSON endpoints need, so no
//! HTTP client crate is pulled in; websockets use tokio-tungstenite.

use futures_util::{SinkExt, StreamExt};
use serde_json::Value;
use std::io;
use std::net::SocketAddr;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A client websocket.
pub type Socket = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// One HTTP request; returns the status code and the body.
pub async fn http(
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: &str,
) -> io::Result<(u16, String)> {
    let (status, _, body) = http_with(addr, method, path, &[], body).await?;
    Ok((status, body))
}

/// One HTTP request with extra headers; returns the status code, the response head and the body.
pub async fn http_with(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &str,
) -> io::Result<(u16, String, String)> {
    let mut stream = TcpStream::connect(addr).await?;
    let extra: String = headers
        .iter()
        .map(|(k, v)| format!("{k}: {v}\r\n"))
        .collect();
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         {extra}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).await?;
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).await?;
    let text = String::from_utf8_lossy(&raw);
    let bad = |why: &str| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{method} {path}: {why}"),
        )
    };
    let (head, body) = text
        .split_once("\r\n\r\n")
        .ok_or_else(|| bad("no header end"))?;
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad("no status code"))?;
    let chunked = head
        .lines()
        .any(|l| l.to_ascii_lowercase().starts_with("transfer-encoding:") && l.contains("chunked"));
    let body = if chunked {
        dechunk(body)
    } else {
        body.to_string()
    };
    Ok((status, head.to_string(), body))
}

fn dechunk(mut s: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = s.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || rest.len() < n {
            break;
        }
        out.push_str(&rest[..n]);
        s = rest[n..].trim_start_matches("\r\n");
    }
    out
}

/// `GET path` as JSON.
pub async fn get_json(addr: SocketAddr, path: &str) -> io::Result<Value> {
    let (status, body) = http(addr, "GET", path, "").await?;
    if status != 200 {
        return Err(io::Error::other(format!(
            "GET {path}: status {status}: {body}"
        )));
    }
    serde_json::from_str(&body).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// Creates a session (`POST /api/session`) and returns its token.
pub async fn new_session(addr: SocketAddr, participant: Option<&str>) -> io::Result<String> {
    let body = match participant {
        Some(p) => serde_json::json!({"participant": p}).to_string(),
        None => String::new(),
    };
    let (status, body) = http(addr, "POST", "/api/session", &body).await?;
    let v: Value =
        serde_json::from_str(&body).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))?;
    match (status, v["token"].as_str()) {
        (200, Some(t)) => Ok(t.to_string()),
        _ => Err(io::Error::other(format!(
            "POST /api/session: status {status}: {body}"
        ))),
    }
}

/// Opens the game websocket for `token`.
pub async fn connect(addr: SocketAddr, token: &str) -> io::Result<Socket> {
    let url = format!("ws://{addr}/ws?token={token}");
    let (socket, _) = tokio_tungstenite::connect_async(url)
        .await
        .map_err(io::Error::other)?;
    Ok(socket)
}

/// Sends one JSON message.
pub async fn send(socket: &mut Socket, msg: &Value) -> io::Result<()> {
    socket
        .send(Message::Text(msg.to_string().into()))
        .await
        .map_err(io::Error::other)
}

/// The next JSON text message, skipping websocket-level frames; `None` when the socket closed.
pub async fn recv(socket: &mut Socket) -> io::Result<Option<Value>> {
    loop {
        match socket.next().await {
            Some(Ok(Message::Text(t))) => {
                return serde_json::from_str(t.as_str())
                    .map(Some)
                    .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
            }
            Some(Ok(Message::Close(_))) | None => return Ok(None),
            Some(Ok(_)) => continue,
            Some(Err(e)) => return Err(io::Error::other(e)),
        }
    }
}
