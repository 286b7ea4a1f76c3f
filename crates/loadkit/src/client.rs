//! A minimal client for the coach server, used by `coach loadtest` and the integration tests.
//!
//! Plain HTTP/1.1 over a `TcpStream` (one request per connection) is all the JSON endpoints need: the
//! bytes are made and read by the `http1` crate (shared with the browser tests' WebDriver client), and
//! websockets use tokio-tungstenite. The `_from` forms bind the connection's local address first, so
//! one process can stand for clients on many loopback addresses (`127.0.0.2`, ...).

use futures_util::{SinkExt, StreamExt};
use serde_json::Value;
use std::io;
use std::net::{IpAddr, SocketAddr};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpSocket, TcpStream};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A client websocket.
pub type Socket = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// One HTTP request; returns the status code and the body (lossy UTF-8: a test reads it as text).
pub async fn http(
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: &str,
) -> io::Result<(u16, String)> {
    let (status, _, body) = http_with_from(None, addr, method, path, &[], body).await?;
    Ok((status, body))
}

/// A TCP connection to `addr`, from local address `from` when given (the port is the system's
/// choice), else from wherever the system routes it.
pub async fn tcp(addr: SocketAddr, from: Option<IpAddr>) -> io::Result<TcpStream> {
    let Some(ip) = from else {
        return TcpStream::connect(addr).await;
    };
    let socket = if ip.is_ipv4() {
        TcpSocket::new_v4()?
    } else {
        TcpSocket::new_v6()?
    };
    socket
        .bind(SocketAddr::new(ip, 0))
        .map_err(|e| io::Error::new(e.kind(), format!("binding a socket to {ip}: {e}")))?;
    socket.connect(addr).await
}

/// One HTTP request with extra headers, from local address `from` when given ([`tcp`]); returns the
/// status code, the response head and the body.
pub async fn http_with_from(
    from: Option<IpAddr>,
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &str,
) -> io::Result<(u16, String, String)> {
    let mut stream = tcp(addr, from).await?;
    stream
        .write_all(&http1::request_with(
            method,
            path,
            &addr.to_string(),
            headers,
            body,
        ))
        .await?;
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).await?;
    let response = http1::parse(&raw)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("{method} {path}: {e}")))?;
    Ok((
        response.status,
        response.head,
        String::from_utf8_lossy(&response.body).into_owned(),
    ))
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
    new_session_from(None, addr, participant).await
}

/// [`new_session`] from local address `from` ([`tcp`]).
pub async fn new_session_from(
    from: Option<IpAddr>,
    addr: SocketAddr,
    participant: Option<&str>,
) -> io::Result<String> {
    let body = match participant {
        Some(p) => serde_json::json!({"participant": p}).to_string(),
        None => String::new(),
    };
    let (status, _, body) = http_with_from(from, addr, "POST", "/api/session", &[], &body).await?;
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
    connect_from(None, addr, token).await
}

/// [`connect`] from local address `from` ([`tcp`]).
pub async fn connect_from(
    from: Option<IpAddr>,
    addr: SocketAddr,
    token: &str,
) -> io::Result<Socket> {
    let url = format!("ws://{addr}/ws?token={token}");
    let stream = tcp(addr, from).await?;
    let (socket, _) = tokio_tungstenite::client_async(url, MaybeTlsStream::Plain(stream))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Serves `answer` once on a local port and returns the port's address.
    async fn answer_once(answer: &'static [u8]) -> SocketAddr {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        tokio::spawn(async move {
            let (mut s, _) = listener.accept().await.unwrap();
            // Read the whole request first: closing with unread bytes would reset the connection.
            let mut request = Vec::new();
            let mut buf = [0u8; 1024];
            while !request.windows(4).any(|w| w == b"\r\n\r\n") {
                match s.read(&mut buf).await {
                    Ok(0) | Err(_) => break,
                    Ok(n) => request.extend_from_slice(&buf[..n]),
                }
            }
            s.write_all(answer).await.unwrap();
        });
        addr
    }

    #[tokio::test]
    async fn a_response_that_is_not_utf8_is_read_lossily_without_a_panic() {
        // The old client decoded lossily first and then sliced the text by the chunk's byte length:
        // the invalid byte became a 3-byte U+FFFD and `&rest[..2]` fell inside it, a panic.
        let addr = answer_once(
            b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n\xffA\r\n0\r\n\r\n",
        )
        .await;
        let (status, body) = http(addr, "GET", "/", "").await.unwrap();
        assert_eq!((status, body.as_str()), (200, "\u{fffd}A"));
    }

    #[tokio::test]
    async fn a_connection_from_a_chosen_loopback_address_arrives_from_it() {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        for from in [[127, 0, 0, 7], [127, 0, 1, 9]] {
            let _client = tcp(addr, Some(IpAddr::from(from))).await.unwrap();
            let (_, peer) = listener.accept().await.unwrap();
            assert_eq!(peer.ip(), IpAddr::from(from));
        }
        let _client = tcp(addr, None).await.unwrap();
        let (_, peer) = listener.accept().await.unwrap();
        assert_eq!(peer.ip(), IpAddr::from([127, 0, 0, 1]));
    }

    #[tokio::test]
    async fn a_source_address_that_is_not_ours_is_an_error_naming_it() {
        // TEST-NET-1: no interface here has it, so the bind fails before any packet is sent.
        let e = tcp(
            "127.0.0.1:9".parse().unwrap(),
            Some(IpAddr::from([192, 0, 2, 1])),
        )
        .await
        .unwrap_err();
        assert!(e.to_string().contains("192.0.2.1"), "{e}");
    }

    #[tokio::test]
    async fn a_bad_response_is_an_error_naming_the_request() {
        let addr =
            answer_once(b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n9\r\nab").await;
        let e = http(addr, "GET", "/healthz", "").await.unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(e.to_string().starts_with("GET /healthz: "), "{e}");
    }
}
