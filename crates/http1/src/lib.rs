//! The HTTP/1.1 exchange of coach's two small clients, without the I/O.
//!
//! The server's test and load-test client (async, tokio) and the browser tests' WebDriver client
//! (blocking, std) both send one JSON request per connection to a local server and read one answer. They
//! differ only in how bytes move, so the bytes themselves are made and read here, once: [`request`]
//! writes the request, [`is_complete`] says when the answer has fully arrived, and [`parse`] splits it
//! into status and body. Only what those clients need: `Connection: close`, a `Content-Length`, chunked or
//! read-to-end body, no TLS, no redirects. Bodies stay bytes, so a response that is not UTF-8 is an
//! error or a lossy string for the caller to choose, never a panic.

use std::fmt;

/// A response's status code, head and (de-chunked) body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Response {
    /// The status code, e.g. 200.
    pub status: u16,
    /// The status line and headers as text (lossy), without the blank line that ends them.
    pub head: String,
    /// The body bytes, de-chunked and cut to `Content-Length` if the response gave one.
    pub body: Vec<u8>,
}

/// Why a response could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadResponse(pub String);

impl fmt::Display for BadResponse {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadResponse {}

/// The bytes of `method path` to `host` with a JSON `body` (may be empty), closing after the answer.
pub fn request(method: &str, path: &str, host: &str, body: &str) -> Vec<u8> {
    request_with(method, path, host, &[], body)
}

/// As [`request`], with extra `(name, value)` headers before the body.
pub fn request_with(
    method: &str,
    path: &str,
    host: &str,
    headers: &[(&str, &str)],
    body: &str,
) -> Vec<u8> {
    let extra: String = headers
        .iter()
        .map(|(k, v)| format!("{k}: {v}\r\n"))
        .collect();
    format!(
        "{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\
         Content-Type: application/json; charset=utf-8\r\n{extra}Content-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// Whether `raw` holds a whole response: headers plus `Content-Length` bytes, or up to the last chunk.
///
/// `false` for a response with neither: its body runs to the end of the stream.
pub fn is_complete(raw: &[u8]) -> bool {
    let Some((head, body)) = split_head(raw) else {
        return false;
    };
    match framing(&head) {
        Framing::Length(n) => body.len() >= n,
        // Complete when decoded, or malformed beyond what more bytes could fix.
        Framing::Chunked => dechunk(body).map_or_else(|e| e != CUT_SHORT, |_| true),
        Framing::ToEnd => false,
    }
}

/// Splits a whole raw response (as read to the end, or until [`is_complete`]) into status and body.
pub fn parse(raw: &[u8]) -> Result<Response, BadResponse> {
    let bad = |why: String| BadResponse(why);
    let (head, body) = split_head(raw).ok_or_else(|| bad("no end of headers".into()))?;
    let status_line = head.lines().next().unwrap_or_default();
    let status = status_line
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad(format!("bad status line {status_line:?}")))?;
    let body = match framing(&head) {
        Framing::Chunked => dechunk(body).map_err(bad)?,
        Framing::Length(n) => body
            .get(..n)
            .ok_or_else(|| bad(format!("body of {} bytes, Content-Length {n}", body.len())))?
            .to_vec(),
        Framing::ToEnd => body.to_vec(),
    };
    Ok(Response { status, head, body })
}

/// How the body's end is known.
enum Framing {
    Length(usize),
    Chunked,
    ToEnd,
}

/// The head as text (lossy: only ASCII header names and numbers are read from it) and the body bytes.
fn split_head(raw: &[u8]) -> Option<(String, &[u8])> {
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
    Some((
        String::from_utf8_lossy(&raw[..split]).into_owned(),
        &raw[split + 4..],
    ))
}

fn framing(head: &str) -> Framing {
    for line in head.lines().skip(1) {
        let line = line.to_ascii_lowercase();
        if line.starts_with("transfer-encoding:") && line.contains("chunked") {
            return Framing::Chunked;
        }
        if let Some(n) = line
            .strip_prefix("content-length:")
            .and_then(|v| v.trim().parse().ok())
        {
            return Framing::Length(n);
        }
    }
    Framing::ToEnd
}

/// The chunked decoder's error for a body that has not fully arrived.
const CUT_SHORT: &str = "chunked body cut short";

/// Decodes a chunked transfer-encoded body; an error if it is cut short or malformed.
fn dechunk(mut data: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    loop {
        let eol = data
            .windows(2)
            .position(|w| w == b"\r\n")
            .ok_or(CUT_SHORT)?;
        let size_text = String::from_utf8_lossy(&data[..eol]);
        let size_hex = size_text.split(';').next().unwrap_or_default().trim();
        let size =
            usize::from_str_radix(size_hex, 16).map_err(|_| format!("chunk size {size_text:?}"))?;
        data = &data[eol + 2..];
        if size == 0 {
            // The last chunk, then optional trailer lines, then an empty line.
            let ended = data.starts_with(b"\r\n") || data.windows(4).any(|w| w == b"\r\n\r\n");
            return if ended {
                Ok(out)
            } else {
                Err(CUT_SHORT.into())
            };
        }
        let chunk = data.get(..size).ok_or(CUT_SHORT.to_string())?;
        out.extend_from_slice(chunk);
        data = data.get(size + 2..).unwrap_or_default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_plain_chunked_and_to_end_answers() {
        let plain = b"HTTP/1.1 200 OK\r\nContent-Length: 12\r\n\r\n{\"value\":1}\n";
        assert_eq!(
            parse(plain).unwrap(),
            Response {
                status: 200,
                head: "HTTP/1.1 200 OK\r\nContent-Length: 12".into(),
                body: b"{\"value\":1}\n".to_vec()
            }
        );
        let chunked = b"HTTP/1.1 404 Not Found\r\nTransfer-Encoding: chunked\r\n\r\n5\r\n{\"a\":\r\n2\r\n2}\r\n0\r\n\r\n";
        assert_eq!(parse(chunked).unwrap().status, 404);
        assert_eq!(parse(chunked).unwrap().body, b"{\"a\":2}");
        let to_end = b"HTTP/1.0 500 Oops\r\nServer: x\r\n\r\nall of it";
        assert_eq!(parse(to_end).unwrap().body, b"all of it");
        assert!(is_complete(plain) && is_complete(chunked) && !is_complete(to_end));
        let with =
            String::from_utf8(request_with("POST", "/x", "h", &[("Cookie", "a=b")], "{}")).unwrap();
        assert!(
            with.contains("\r\nCookie: a=b\r\nContent-Length: 2\r\n\r\n{}"),
            "{with}"
        );
        assert!(
            !is_complete(&plain[..plain.len() - 1]) && !is_complete(&chunked[..chunked.len() - 2])
        );
    }

    #[test]
    fn bad_answers_are_errors_not_panics() {
        assert!(parse(b"HTTP/1.1 200 OK\r\n").is_err());
        assert!(parse(b"nonsense\r\n\r\n").is_err());
        assert!(parse(b"HTTP/1.1 200 OK\r\nContent-Length: 9\r\n\r\nshort").is_err());
        let malformed = b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\nab\r\n";
        assert!(parse(malformed).is_err());
        assert!(
            is_complete(malformed),
            "no more bytes can fix a bad chunk size"
        );
        assert!(parse(b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n9\r\nab").is_err());
        // Invalid UTF-8 inside and across chunks (the old client sliced a lossy string here and
        // panicked: U+FFFD is three bytes where the response had one).
        let raw = b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n3\r\n\xff\xfeA\r\n2\r\n\xc3B\r\n0\r\n\r\n";
        assert_eq!(parse(raw).unwrap().body, b"\xff\xfeA\xc3B");
        // A head that is not UTF-8 is read lossily, not refused.
        let head = b"HTTP/1.1 204 No Content\r\nX-Name: \xff\r\nContent-Length: 0\r\n\r\n";
        assert_eq!(parse(head).unwrap().status, 204);
    }

    #[test]
    fn the_request_carries_its_body_length() {
        let r = String::from_utf8(request(
            "POST",
            "/api/session",
            "127.0.0.1:9",
            "{\"a\":\"é\"}",
        ))
        .unwrap();
        assert!(r.starts_with("POST /api/session HTTP/1.1\r\nHost: 127.0.0.1:9\r\n"));
        assert!(r.contains("Content-Length: 10\r\n"), "{r}");
        assert!(r.ends_with("\r\n\r\n{\"a\":\"é\"}"));
    }
}
