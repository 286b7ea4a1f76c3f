//! One HTTP/1.1 request with a JSON body to a local server, and its JSON answer.
//!
//! The bytes are made and read by the `http1` crate (shared with the server's test client); this module
//! moves them over a blocking socket with a read timeout and decodes the body as JSON. Each call opens a
//! fresh connection, which costs nothing on loopback.

use crate::{Error, Result};
use serde_json::Value;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// Sends `method path` with an optional JSON body to `127.0.0.1:port`; returns the status and JSON body.
pub fn request(port: u16, method: &str, path: &str, body: Option<&Value>) -> Result<(u16, Value)> {
    let call = format!("{method} {path}");
    let io = |source| Error::Io {
        call: call.clone(),
        source,
    };
    let mut stream = TcpStream::connect(("127.0.0.1", port)).map_err(io)?;
    // Generous: a navigation or an async script can take seconds; a hung driver must still fail the test.
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .map_err(io)?;
    let payload = body.map(Value::to_string).unwrap_or_default();
    let host = format!("127.0.0.1:{port}");
    stream
        .write_all(&http1::request(method, path, &host, &payload))
        .map_err(io)?;
    // chromedriver may keep the connection open despite `Connection: close`, so read until the answer
    // is complete (by its Content-Length or final chunk) rather than until end of stream.
    let mut raw = Vec::new();
    let mut buf = [0u8; 16 * 1024];
    while !http1::is_complete(&raw) {
        let n = stream.read(&mut buf).map_err(io)?;
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&buf[..n]);
    }
    parse_response(&raw).map_err(|message| Error::Protocol { call, message })
}

/// Splits a raw HTTP response into status and JSON body (empty body = `null`).
fn parse_response(raw: &[u8]) -> std::result::Result<(u16, Value), String> {
    let response = http1::parse(raw).map_err(|e| e.to_string())?;
    if response.body.iter().all(u8::is_ascii_whitespace) {
        return Ok((response.status, Value::Null));
    }
    let json =
        serde_json::from_slice(&response.body).map_err(|e| format!("body is not JSON: {e}"))?;
    Ok((response.status, json))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_become_json_or_a_named_error() {
        let plain = b"HTTP/1.1 200 OK\r\nContent-Length: 12\r\n\r\n{\"value\":1}\n";
        assert_eq!(
            parse_response(plain).unwrap(),
            (200, serde_json::json!({"value": 1}))
        );
        let empty = b"HTTP/1.1 200 OK\r\nContent-Length: 0\r\n\r\n";
        assert_eq!(parse_response(empty).unwrap(), (200, Value::Null));
        assert!(parse_response(b"HTTP/1.1 200 OK\r\n").is_err());
        let not_json = parse_response(b"HTTP/1.1 200 OK\r\n\r\nnot json").unwrap_err();
        assert!(not_json.starts_with("body is not JSON"), "{not_json}");
        let not_utf8 =
            b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n\xffA\r\n0\r\n\r\n";
        assert!(parse_response(not_utf8).is_err());
    }
}
