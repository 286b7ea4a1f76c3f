//! The server's edge (issues 20 and 22): who the client is behind a trusted proxy, slow bodies,
//! the admin's failed-login delay per address, websocket message limits, `/metrics` access and
//! the security headers. Every client is on loopback; the attacker or proxy is bound to another
//! loopback address (127.0.0.2, 127.0.1.x).

use crate::study_support;

use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use server::study_web::{start_study, StudyServer};
use server::ServerConfig;
use std::net::{IpAddr, SocketAddr};
use std::time::Duration;
use study_support::{data_dir, server_config, study_toml, Reply, ADMIN, LIMIT};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpSocket, TcpStream};
use tokio_tungstenite::tungstenite::Message;

fn ip(s: &str) -> IpAddr {
    s.parse().unwrap()
}

/// A TCP connection to `addr` from source address `src`.
async fn connect_from(src: IpAddr, addr: SocketAddr) -> TcpStream {
    let sock = if addr.is_ipv4() {
        TcpSocket::new_v4()
    } else {
        TcpSocket::new_v6()
    }
    .expect("socket");
    sock.bind(SocketAddr::new(src, 0)).expect("bind the source");
    sock.connect(addr).await.expect("connect")
}

/// As [`connect_from`], `None` if the connection is refused.
async fn try_connect_from(src: IpAddr, addr: SocketAddr) -> Option<TcpStream> {
    let sock = TcpSocket::new_v4().ok()?;
    sock.bind(SocketAddr::new(src, 0)).ok()?;
    sock.connect(addr).await.ok()
}

/// Parses a whole `Connection: close` response.
fn parse(raw: &[u8]) -> Reply {
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .unwrap_or(raw.len());
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let mut lines = head.lines();
    let status = lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let body = String::from_utf8_lossy(raw.get(split + 4..).unwrap_or_default()).to_string();
    Reply {
        status,
        headers,
        body,
    }
}

/// One request from `src` with extra headers; the whole answer (status 0 if none came).
async fn request_from(
    src: IpAddr,
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: &str,
    headers: &[(&str, &str)],
) -> Reply {
    let mut s = connect_from(src, addr).await;
    let mut req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n",
        body.len()
    );
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    req.push_str(body);
    let _ = s.write_all(req.as_bytes()).await;
    let mut raw = Vec::new();
    let _ = tokio::time::timeout(LIMIT, s.read_to_end(&mut raw)).await;
    parse(&raw)
}

/// A study server with `edit` applied to the server config and `per_minute` new ids per address.
async fn study_server(
    name: &str,
    per_minute: u32,
    edit: impl FnOnce(&mut ServerConfig),
) -> StudyServer {
    let data = data_dir(name);
    let mut config = server_config(&data);
    edit(&mut config);
    let text = study_toml(1, 20, 20).replace(
        "new_ids_per_ip_per_minute = 10000",
        &format!("new_ids_per_ip_per_minute = {per_minute}"),
    );
    let study = study::StudyConfig::parse("edge-study.toml", &text).expect("study parses");
    start_study(config, study)
        .await
        .expect("study server starts")
}

/// `POST /study/api/enter` for a new id from `src` with extra headers; the status.
async fn enter(src: IpAddr, addr: SocketAddr, id: &str, headers: &[(&str, &str)]) -> u16 {
    let body = json!({ "participant": id }).to_string();
    request_from(src, addr, "POST", "/study/api/enter", &body, headers)
        .await
        .status
}

// ---------------------------------------------------------------------------------------------
// Trusted proxies (issue 20 §1)

/// From a peer that is not a trusted proxy, `X-Forwarded-For` and `Forwarded` change nothing:
/// three new ids a minute from 127.0.0.2 whatever it claims to forward for. From the trusted
/// proxy (127.0.0.1), each forwarded client has a budget of its own (before: all shared the
/// proxy's, and the fourth was refused).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn forwarded_addresses_count_only_from_a_trusted_proxy() {
    let server = study_server("xff-trust", 3, |c| {
        c.net.trusted_proxies = vec!["127.0.0.1/32".into()];
    })
    .await;
    let addr = server.server.addr;
    let attacker = ip("127.0.0.2");
    let mut got = Vec::new();
    for i in 0..6 {
        let forged = format!("198.51.100.{i}");
        let fwd = format!("for={forged}");
        got.push(
            enter(
                attacker,
                addr,
                &format!("spoof-{i}"),
                &[("X-Forwarded-For", &forged), ("Forwarded", &fwd)],
            )
            .await,
        );
    }
    assert_eq!(
        got,
        [200, 200, 200, 429, 429, 429],
        "an untrusted peer's headers are ignored"
    );
    let proxy = ip("127.0.0.1");
    for i in 0..8 {
        let client = format!("203.0.113.{i}");
        let status = enter(
            proxy,
            addr,
            &format!("proxied-{i}"),
            &[("X-Forwarded-For", &client)],
        )
        .await;
        assert_eq!(status, 200, "client {client} has its own budget");
    }
    // One forwarded client still has only its three.
    let statuses: Vec<u16> = futures_util::future::join_all((0..4).map(|i| {
        let id = format!("same-{i}");
        async move { enter(proxy, addr, &id, &[("X-Forwarded-For", "192.0.2.44")]).await }
    }))
    .await;
    assert_eq!(
        statuses.iter().filter(|s| **s == 200).count(),
        3,
        "{statuses:?}"
    );
    assert_eq!(
        statuses.iter().filter(|s| **s == 429).count(),
        1,
        "{statuses:?}"
    );
    server.stop().await.unwrap();
}

/// Two proxies in a row (a CDN at 10.0.0.5 in front of the local proxy): the client is the
/// rightmost untrusted entry, so the forged entries a client puts left of it do not help.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_chain_of_proxies_finds_the_client_and_ignores_forged_entries() {
    let server = study_server("xff-chain", 2, |c| {
        c.net.trusted_proxies = vec!["127.0.0.1".into(), "10.0.0.0/8".into()];
    })
    .await;
    let addr = server.server.addr;
    let mut got = Vec::new();
    for i in 0..4 {
        let chain = format!("6.6.6.{i}, 203.0.113.9, 10.0.0.5");
        got.push(
            enter(
                ip("127.0.0.1"),
                addr,
                &format!("chain-{i}"),
                &[("X-Forwarded-For", &chain)],
            )
            .await,
        );
    }
    assert_eq!(got, [200, 200, 429, 429], "one client, whatever it forged");
    // Forwarded (RFC 7239) works the same, with IPv6 clients in brackets.
    let mut got = Vec::new();
    for i in 0..3 {
        let fwd = format!(
            "for=\"[2001:db8::{i}]\", for=\"[2001:db8:0:0:1::9]:443\";proto=https, for=10.0.0.5"
        );
        got.push(
            enter(
                ip("127.0.0.1"),
                addr,
                &format!("fwd-{i}"),
                &[("Forwarded", &fwd)],
            )
            .await,
        );
    }
    assert_eq!(got, [200, 200, 429]);
    server.stop().await.unwrap();
}

/// The server on `::1` trusting `::1`: IPv6 clients are told apart by their /64 prefix.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ipv6_proxy_and_clients() {
    let data = data_dir("xff-v6");
    let mut config = server_config(&data);
    config.server.addr = "[::1]:0".parse().unwrap();
    config.net.trusted_proxies = vec!["::1/128".into()];
    let text = study_toml(1, 20, 20).replace(
        "new_ids_per_ip_per_minute = 10000",
        "new_ids_per_ip_per_minute = 2",
    );
    let study = study::StudyConfig::parse("edge-study.toml", &text).unwrap();
    let server = match start_study(config, study).await {
        Ok(s) => s,
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("SKIPPED: cannot listen on [::1] here: {e}");
            return;
        }
        Err(e) => panic!("listening on [::1]: {e}"),
    };
    let addr = server.server.addr;
    let me = ip("::1");
    let a = [
        enter(me, addr, "v6-a1", &[("X-Forwarded-For", "2001:db8:1:1::1")]).await,
        enter(me, addr, "v6-a2", &[("X-Forwarded-For", "2001:db8:1:1::2")]).await,
        enter(
            me,
            addr,
            "v6-a3",
            &[("X-Forwarded-For", "2001:db8:1:1:ffff::3")],
        )
        .await,
    ];
    assert_eq!(a, [200, 200, 429], "one /64, one budget");
    let b = enter(me, addr, "v6-b1", &[("X-Forwarded-For", "2001:db8:1:2::1")]).await;
    assert_eq!(b, 200, "another /64");
    let c = enter(me, addr, "v6-c1", &[("X-Forwarded-For", "192.0.2.7")]).await;
    assert_eq!(c, 200, "an IPv4 client behind an IPv6 proxy");
    server.stop().await.unwrap();
}

/// Malformed forwarding headers from the trusted proxy get a 400 that names the header; a huge
/// forged prefix is never read; headers past the head limit get 431; nothing panics, and the
/// server answers afterwards.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_and_oversized_forwarding_headers() {
    let server = study_server("xff-bad", 100, |c| {
        c.net.trusted_proxies = vec!["127.0.0.1".into()];
    })
    .await;
    let addr = server.server.addr;
    let me = ip("127.0.0.1");
    for (k, v) in [
        ("X-Forwarded-For", "not an address"),
        ("X-Forwarded-For", "1.2.3.4:99999999"),
        ("X-Forwarded-For", "[::1"),
        ("Forwarded", "proto=https"),
        ("Forwarded", "for=unknown"),
    ] {
        let r = request_from(me, addr, "GET", "/healthz", "", &[(k, v)]).await;
        assert_eq!(r.status, 400, "{k}: {v}: {}", r.body);
        assert_eq!(r.json()["error"], "bad_forwarded", "{}", r.body);
        assert!(r.body.contains(k), "the error names {k}: {}", r.body);
    }
    let long_chain = vec!["127.0.0.1"; 40].join(", ");
    let r = request_from(
        me,
        addr,
        "GET",
        "/healthz",
        "",
        &[("X-Forwarded-For", &long_chain)],
    )
    .await;
    assert_eq!(r.status, 400, "{}", r.body);
    let forged = format!("{}203.0.113.9", "junk, ".repeat(8000));
    let r = request_from(
        me,
        addr,
        "GET",
        "/healthz",
        "",
        &[("X-Forwarded-For", &forged)],
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
    let huge = "1".repeat(300_000);
    let r = request_from(
        me,
        addr,
        "GET",
        "/healthz",
        "",
        &[("X-Forwarded-For", &huge)],
    )
    .await;
    assert_eq!(r.status, 431, "a head past net.max_head_bytes: {}", r.body);
    // From an untrusted peer the same garbage is ignored.
    let r = request_from(
        ip("127.0.0.2"),
        addr,
        "GET",
        "/healthz",
        "",
        &[("X-Forwarded-For", "not an address")],
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
    let r = request_from(me, addr, "GET", "/healthz", "", &[]).await;
    assert_eq!(r.status, 200);
    server.stop().await.unwrap();
}

// ---------------------------------------------------------------------------------------------
// Slow bodies (issue 22 §1)

/// The drip-feed: connections from 127.0.0.2 that each POST a device refusal with
/// `Content-Length: 2000`, send `{`, then a byte every 200 ms. Every one gets 408 and is closed
/// (before: they were never cut), and afterwards `/healthz` from that same address answers
/// while the drippers still hold their sockets open and keep writing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_bodies_get_408_and_free_their_places() {
    const N: usize = 16;
    let server = study_server("drip", 100, |c| {
        c.net.max_connections_per_ip = N;
        c.net.body_timeout_ms = 3000;
        c.net.body_min_bytes_per_s = 500;
    })
    .await;
    let addr = server.server.addr;
    let attacker = ip("127.0.0.2");
    let mut drips = Vec::new();
    for _ in 0..N {
        let mut s = connect_from(attacker, addr).await;
        let head = format!(
            "POST /study/api/device-refusal HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
             Content-Length: 2000\r\n\r\n{{"
        );
        s.write_all(head.as_bytes()).await.unwrap();
        drips.push(s);
    }
    // Every place of the address is taken: a new connection from it is closed at once.
    let r = request_from(attacker, addr, "GET", "/healthz", "", &[]).await;
    assert_eq!(r.status, 0, "the address's places are all held: {r:?}");
    // Drip until each socket has its answer.
    let mut answers: Vec<Option<Vec<u8>>> = vec![None; N];
    let t = std::time::Instant::now();
    while answers.iter().any(Option::is_none) {
        assert!(
            t.elapsed() < LIMIT,
            "some drips were never cut: {answers:?}"
        );
        for (i, s) in drips.iter_mut().enumerate() {
            if answers[i].is_some() {
                continue;
            }
            let _ = s.write_all(b" ").await;
            let mut buf = vec![0u8; 4096];
            if let Ok(Ok(n)) =
                tokio::time::timeout(Duration::from_millis(5), s.read(&mut buf)).await
            {
                buf.truncate(n);
                answers[i] = Some(buf);
            }
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    for a in answers.iter().flatten() {
        let r = parse(a);
        assert_eq!(r.status, 408, "{}", String::from_utf8_lossy(a));
        assert_eq!(r.header("connection"), Some("close"), "{r:?}");
        assert_eq!(r.json()["error"], "body_timeout", "{}", r.body);
    }
    // The drippers keep their ends open; the server closed its: the address can connect again.
    let healthz = tokio::time::timeout(LIMIT, async {
        loop {
            let r = request_from(attacker, addr, "GET", "/healthz", "", &[]).await;
            if r.status == 200 {
                return r;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
    .await
    .expect("/healthz from the dripping address answers");
    assert_eq!(healthz.status, 200);
    for s in drips.iter_mut() {
        let mut buf = [0u8; 64];
        let n = tokio::time::timeout(Duration::from_secs(2), s.read(&mut buf)).await;
        assert!(
            matches!(n, Ok(Ok(0)) | Ok(Err(_))),
            "closed by the server: {n:?}"
        );
    }
    // A body that arrives at a fair pace is not cut.
    let body = json!({"reasons": ["small-window"], "width": 300, "height": 200}).to_string();
    let mut s = connect_from(attacker, addr).await;
    let head = format!(
        "POST /study/api/device-refusal HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).await.unwrap();
    for chunk in body.as_bytes().chunks(20) {
        s.write_all(chunk).await.unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let mut raw = Vec::new();
    tokio::time::timeout(LIMIT, s.read_to_end(&mut raw))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(parse(&raw).status, 204, "{}", String::from_utf8_lossy(&raw));
    server.stop().await.unwrap();
}

// ---------------------------------------------------------------------------------------------
// The admin's failed logins (issue 22 §8)

/// 40 wrong tokens at once from 127.0.0.2 wait their address's turn (4 a second); the admin's
/// stale cookie from 127.0.0.1 is answered before them (before: one gate for the whole server,
/// so it waited behind all 40, about 10 s).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn failed_logins_are_delayed_per_address() {
    let server = study_server("fail-gate", 100, |_| {}).await;
    let addr = server.server.addr;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let mut guesses = Vec::new();
    for i in 0..40 {
        let done = std::sync::Arc::clone(&done);
        guesses.push(tokio::spawn(async move {
            let body = json!({ "token": format!("wrong-guess-{i:04}-xxxxxxxx") }).to_string();
            let r = request_from(
                ip("127.0.0.2"),
                addr,
                "POST",
                "/admin/api/login",
                &body,
                &[],
            )
            .await;
            done.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            r.status
        }));
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let r = request_from(
        ip("127.0.0.1"),
        addr,
        "GET",
        "/admin/api/overview",
        "",
        &[("Cookie", "coach_admin=0123456789abcdef0123456789abcdef")],
    )
    .await;
    let before = done.load(std::sync::atomic::Ordering::SeqCst);
    assert_eq!(r.status, 401, "{}", r.body);
    assert!(
        before < 20,
        "the other address waited for {before} of the 40 failures to be answered first"
    );
    for g in guesses {
        assert_eq!(g.await.unwrap(), 401);
    }
    server.stop().await.unwrap();
}

// ---------------------------------------------------------------------------------------------
// Websocket limits (issue 22 §8)

async fn plain_server(name: &str, edit: impl FnOnce(&mut ServerConfig)) -> server::RunningServer {
    let data = data_dir(name);
    let mut c = server_config(&data);
    c.game.horizon = 2000;
    c.game.tick_ms = 50;
    edit(&mut c);
    server::start_default(c).await.expect("server starts")
}

/// 20,000 pings on one socket: past `net.ws_message_burst` at `net.ws_messages_per_s` the
/// server closes it with 1008 (before: every one was answered).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_socket_past_its_message_rate_is_closed_with_1008() {
    let server = plain_server("ws-rate", |_| {}).await;
    let addr = server.addr;
    let token = loadkit::client::new_session(addr, None).await.unwrap();
    let ws = loadkit::client::connect(addr, &token).await.unwrap();
    let (mut tx, mut rx) = ws.split();
    let sender = tokio::spawn(async move {
        let mut sent = 0;
        for id in 0..20_000u64 {
            let ping = json!({"v": 1, "type": "ping", "id": id, "client_time": 0.0}).to_string();
            if tx.send(Message::text(ping)).await.is_err() {
                break;
            }
            sent += 1;
        }
        sent
    });
    let mut pongs = 0;
    let code = loop {
        match tokio::time::timeout(LIMIT, rx.next())
            .await
            .expect("in time")
        {
            Some(Ok(Message::Close(f))) => break f.map(|f| u16::from(f.code)),
            Some(Ok(Message::Text(t))) => {
                let v: Value = serde_json::from_str(t.as_str()).unwrap_or(Value::Null);
                if v["type"] == "pong" {
                    pongs += 1;
                }
            }
            Some(Ok(_)) => {}
            Some(Err(_)) | None => break None,
        }
    };
    let sent = sender.await.unwrap();
    assert_eq!(
        code,
        Some(1008),
        "closed for its rate after {pongs} pongs ({sent} sent)"
    );
    let burst = server.app.config.net.ws_message_burst as usize;
    assert!(pongs <= burst + 200, "{pongs} pongs of {sent}");
    server.stop().await.unwrap();
}

/// A 70 KB frame (over `net.max_frame_bytes`, 64 KiB) is answered with close 1009, as
/// docs/protocol.md says (before: the connection was reset).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversize_frame_closes_with_1009() {
    let server = plain_server("ws-big", |_| {}).await;
    let addr = server.addr;
    // 70 KB as in the issue, and 4 MB: a client still writing when the server stops reading.
    for size in [70_000, 70_000, 4_000_000] {
        let token = loadkit::client::new_session(addr, None).await.unwrap();
        let ws = loadkit::client::connect(addr, &token).await.unwrap();
        let (mut tx, mut rx) = ws.split();
        let big = format!(
            "{{\"v\":1,\"type\":\"ping\",\"id\":1,\"pad\":\"{}\"}}",
            "x".repeat(size)
        );
        let writer = tokio::spawn(async move { tx.send(Message::text(big)).await.is_ok() });
        let code = loop {
            match tokio::time::timeout(LIMIT, rx.next())
                .await
                .expect("in time")
            {
                Some(Ok(Message::Close(f))) => break f.map(|f| u16::from(f.code)),
                Some(Ok(_)) => {}
                Some(Err(e)) => {
                    panic!("{size} bytes: the connection failed before a close frame: {e}")
                }
                None => break None,
            }
        };
        assert_eq!(code, Some(1009), "{size} bytes");
        writer.abort();
    }
    server.stop().await.unwrap();
}

// ---------------------------------------------------------------------------------------------
// /metrics (issue 22 §8)

/// By default `/metrics` answers a local, unproxied request and the admin token, and no one
/// else (before: anyone).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_are_for_loopback_or_the_admin_by_default() {
    let server = study_server("metrics", 100, |c| {
        c.net.trusted_proxies = vec!["127.0.0.1".into()];
    })
    .await;
    let addr = server.server.addr;
    let get = |src: &'static str, headers: Vec<(&'static str, String)>| async move {
        let h: Vec<(&str, &str)> = headers.iter().map(|(k, v)| (*k, v.as_str())).collect();
        request_from(ip(src), addr, "GET", "/metrics", "", &h).await
    };
    // Loopback (all of 127.0.0.0/8 is this host) and unproxied: allowed.
    assert_eq!(get("127.0.0.1", vec![]).await.status, 200);
    assert_eq!(get("127.0.0.2", vec![]).await.status, 200);
    // A stranger relayed by the trusted proxy (127.0.0.1 here): refused.
    let r = get("127.0.0.1", vec![("X-Forwarded-For", "203.0.113.5".into())]).await;
    assert_eq!(r.status, 403, "{}", r.body);
    assert!(r.body.contains("server.metrics"), "{}", r.body);
    // An untrusted local proxy relaying someone (its headers name no client): refused too.
    let r = get("127.0.0.2", vec![("X-Forwarded-For", "203.0.113.5".into())]).await;
    assert_eq!(r.status, 403, "{}", r.body);
    let r = get("127.0.0.2", vec![("Forwarded", "for=203.0.113.5".into())]).await;
    assert_eq!(r.status, 403, "{}", r.body);
    // The admin token opens it from anywhere.
    let via = vec![
        ("X-Forwarded-For", "203.0.113.5".to_string()),
        ("Authorization", format!("Bearer {ADMIN}")),
    ];
    assert_eq!(get("127.0.0.1", via).await.status, 200);
    let wrong = vec![
        ("X-Forwarded-For", "203.0.113.5".to_string()),
        ("Authorization", "Bearer nope".to_string()),
    ];
    assert_eq!(get("127.0.0.1", wrong).await.status, 403);
    server.stop().await.unwrap();
    let open = study_server("metrics-open", 100, |c| {
        c.server.metrics = server::config::MetricsAccess::Open;
    })
    .await;
    let r = request_from(
        ip("127.0.0.2"),
        open.server.addr,
        "GET",
        "/metrics",
        "",
        &[],
    )
    .await;
    assert_eq!(r.status, 200);
    open.stop().await.unwrap();
    let admin = study_server("metrics-admin", 100, |c| {
        c.server.metrics = server::config::MetricsAccess::Admin;
    })
    .await;
    let r = request_from(
        ip("127.0.0.1"),
        admin.server.addr,
        "GET",
        "/metrics",
        "",
        &[],
    )
    .await;
    assert_eq!(r.status, 403, "admin only: even loopback needs the token");
    admin.stop().await.unwrap();
}

// ---------------------------------------------------------------------------------------------
// Security headers (issue 22 §8)

/// Every response carries the CSP, `nosniff` and `no-referrer`; the participant pages' frame
/// ancestors follow `server.frame_ancestors`; the admin's are always `'none'`, with
/// `X-Frame-Options: DENY` (before: no such headers at all).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_page_sends_the_security_headers() {
    for embed in [None, Some("https://app.example.org")] {
        let server = study_server("headers", 100, |c| {
            c.server.web = Some(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web"));
            c.server.frame_ancestors = embed.iter().map(|s| s.to_string()).collect();
        })
        .await;
        let addr = server.server.addr;
        for path in [
            "/",
            "/study/",
            "/study/study.js",
            "/index.html",
            "/healthz",
            "/study/api/texts",
            "/study/admin.html",
            "/admin",
            "/admin/api/overview",
            "/no-such-file",
        ] {
            let r = request_from(ip("127.0.0.1"), addr, "GET", path, "", &[]).await;
            assert!(r.status != 0, "{path}");
            let csp = r
                .header("content-security-policy")
                .unwrap_or_else(|| panic!("{path}: no CSP"));
            for part in [
                "default-src 'self'",
                "script-src 'self'",
                "object-src 'none'",
            ] {
                assert!(csp.contains(part), "{path}: {csp}");
            }
            assert!(
                !csp.contains("unsafe-inline") && !csp.contains("unsafe-eval"),
                "{csp}"
            );
            assert_eq!(
                r.header("x-content-type-options"),
                Some("nosniff"),
                "{path}"
            );
            assert_eq!(r.header("referrer-policy"), Some("no-referrer"), "{path}");
            let admin = path.starts_with("/admin") || path.starts_with("/study/admin");
            if admin {
                assert!(csp.ends_with("frame-ancestors 'none'"), "{path}: {csp}");
                assert_eq!(r.header("x-frame-options"), Some("DENY"), "{path}");
            } else {
                let want = format!("frame-ancestors {}", embed.unwrap_or("'none'"));
                assert!(csp.ends_with(&want), "{path}: {csp}");
            }
        }
        server.stop().await.unwrap();
    }
}

/// The policy forbids inline script, handlers and style attributes: the pages have none.
#[test]
fn the_web_pages_hold_no_inline_script_or_style() {
    let web = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web");
    let mut checked = 0;
    let mut stack = vec![web];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            if !matches!(ext, "html" | "js") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            let lower = text.to_ascii_lowercase();
            checked += 1;
            if ext == "html" {
                for (i, _) in lower.match_indices("<script") {
                    let tag = &lower[i..lower[i..].find('>').map_or(lower.len(), |j| i + j)];
                    assert!(tag.contains(" src="), "{}: inline <script>", p.display());
                }
                assert!(
                    !lower.contains("<style"),
                    "{}: a <style> block",
                    p.display()
                );
            }
            if ext == "html" {
                assert!(
                    !lower.contains("javascript:"),
                    "{}: a javascript: URL",
                    p.display()
                );
            }
            for bad in [
                " style=\"",
                " style='",
                " onclick=",
                " onload=",
                " onerror=",
                " onsubmit=",
                " oninput=",
                " onchange=",
            ] {
                assert!(!lower.contains(bad), "{}: {bad}", p.display());
            }
            assert!(
                !text.contains("eval(") && !text.contains("new Function("),
                "{}",
                p.display()
            );
        }
    }
    assert!(checked >= 10, "{checked} files checked");
}

// ---------------------------------------------------------------------------------------------
// Launch day behind Caddy (issue 20: "Behind Caddy, the launch-day run lets every participant in")

/// A participant's browser with its own source address: keeps the cookie.
struct Browser {
    src: IpAddr,
    addr: SocketAddr,
    host: String,
    cookie: Option<String>,
}

impl Browser {
    async fn call(&mut self, method: &str, path: &str, body: Value) -> Reply {
        let body = if body.is_null() {
            String::new()
        } else {
            body.to_string()
        };
        let host = self.host.clone();
        let mut headers = vec![("Host", host.as_str())];
        let cookie = self.cookie.clone();
        if let Some(c) = cookie.as_deref() {
            headers.push(("Cookie", c));
        }
        let r = request_raw(self.src, self.addr, method, path, &body, &headers).await;
        if let Some(set) = r.header("set-cookie") {
            self.cookie = set.split(';').next().map(str::to_string);
        }
        r
    }
}

/// As [`request_from`], with the `Host` header given by the caller.
async fn request_raw(
    src: IpAddr,
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: &str,
    headers: &[(&str, &str)],
) -> Reply {
    let Some(mut s) = try_connect_from(src, addr).await else {
        return parse(b"");
    };
    let mut req = format!(
        "{method} {path} HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
        body.len()
    );
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    req.push_str(body);
    let _ = s.write_all(req.as_bytes()).await;
    let mut raw = Vec::new();
    let _ = tokio::time::timeout(LIMIT, s.read_to_end(&mut raw)).await;
    let mut r = parse(&raw);
    if r.header("transfer-encoding")
        .is_some_and(|v| v.contains("chunked"))
    {
        r.body = dechunk(&r.body);
    }
    r
}

fn dechunk(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some((size, after)) = rest.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || after.len() < n {
            break;
        }
        out.push_str(&after[..n]);
        rest = after[n..].strip_prefix("\r\n").unwrap_or(&after[n..]);
    }
    out
}

/// Whether the participant got as far as a game ticket: entry, consent, instructions, play.
async fn reaches_a_game(mut b: Browser, id: String) -> Result<(), String> {
    let steps = [
        ("POST", "/study/api/enter", json!({ "participant": id })),
        ("POST", "/study/api/advance", json!({"event": "begin"})),
        (
            "POST",
            "/study/api/advance",
            json!({"event": "consent", "agreed": true}),
        ),
        (
            "POST",
            "/study/api/advance",
            json!({"event": "instructions-done"}),
        ),
        ("POST", "/study/api/play", Value::Null),
    ];
    for (method, path, body) in steps {
        let r = b.call(method, path, body).await;
        if r.status != 200 {
            return Err(format!("{path}: {} {}", r.status, r.body));
        }
    }
    Ok(())
}

/// A Caddy (Debian's) in front of `upstream`, on a free loopback port; killed on drop.
struct Caddy {
    child: std::process::Child,
    addr: SocketAddr,
}

impl Drop for Caddy {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

async fn caddy(upstream: SocketAddr, dir: &std::path::Path) -> Caddy {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let file = dir.join("Caddyfile");
    std::fs::write(
        &file,
        format!(
            "{{\n\tadmin off\n\tauto_https off\n}}\n\
             http://127.0.0.1:{port} {{\n\tbind 127.0.0.1\n\treverse_proxy {upstream}\n}}\n"
        ),
    )
    .unwrap();
    let child = std::process::Command::new("caddy")
        .args(["run", "--adapter", "caddyfile", "--config"])
        .arg(&file)
        .env("HOME", dir)
        .env("XDG_DATA_HOME", dir.join("data"))
        .env("XDG_CONFIG_HOME", dir.join("config"))
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.join("caddy.log")).unwrap())
        .spawn()
        .expect("starting caddy");
    let c = Caddy { child, addr };
    let t = std::time::Instant::now();
    loop {
        let r = request_raw(
            ip("127.0.0.1"),
            addr,
            "GET",
            "/healthz",
            "",
            &[("Host", &addr.to_string())],
        )
        .await;
        if r.status == 200 {
            break;
        }
        assert!(
            t.elapsed() < LIMIT,
            "caddy did not come up: {}",
            std::fs::read_to_string(dir.join("caddy.log")).unwrap_or_default()
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    c
}

/// 200 new participants, each from its own loopback address (127.0.1.1 ..), through Caddy in
/// front of the study server with the default per-address limits: how many reach a game.
async fn launch_day(trusted: bool) -> (usize, Vec<String>, u16) {
    let data = data_dir(if trusted {
        "launch-after"
    } else {
        "launch-before"
    });
    let mut config = server_config(&data);
    config.server.max_games = 1000;
    let defaults = server::config::NetSection::default();
    config.net.request_burst = defaults.request_burst;
    config.net.requests_per_ip_per_s = defaults.requests_per_ip_per_s;
    if trusted {
        config.net.trusted_proxies = vec!["127.0.0.1/32".into()];
    }
    let text = study_toml(1, 20, 20).replace(
        "new_ids_per_ip_per_minute = 10000",
        "new_ids_per_ip_per_minute = 30",
    );
    let study = study::StudyConfig::parse("launch.toml", &text).unwrap();
    let server = start_study(config, study).await.unwrap();
    let proxy = caddy(server.server.addr, &data).await;
    let host = proxy.addr.to_string();
    let mut people = tokio::task::JoinSet::new();
    for i in 0..200u32 {
        let b = Browser {
            src: IpAddr::V4(std::net::Ipv4Addr::new(
                127,
                0,
                1 + (i / 250) as u8,
                1 + (i % 250) as u8,
            )),
            addr: proxy.addr,
            host: host.clone(),
            cookie: None,
        };
        people.spawn(reaches_a_game(b, format!("launch-{i:03}")));
    }
    let mut ok = 0;
    let mut refused = Vec::new();
    while let Some(r) = people.join_next().await {
        match r.unwrap() {
            Ok(()) => ok += 1,
            Err(e) => refused.push(e),
        }
    }
    // A client talking to the server directly, forging the header: its own address's budget.
    let mut direct = 0;
    for i in 0..40 {
        let forged = format!("198.51.100.{i}");
        let s = enter(
            ip("127.0.0.3"),
            server.server.addr,
            &format!("direct-{i}"),
            &[("X-Forwarded-For", &forged)],
        )
        .await;
        if s == 200 {
            direct += 1;
        }
    }
    drop(proxy);
    server.stop().await.unwrap();
    (ok, refused, direct)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn launch_day_behind_caddy_lets_every_participant_in() {
    let found = std::process::Command::new("caddy")
        .arg("version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("CI").is_none(),
            "caddy is not installed (.ci/run installs Debian's caddy)"
        );
        eprintln!("SKIPPED: caddy is not installed (apt-get install caddy)");
        return;
    }
    let (before, before_refused, _) = launch_day(false).await;
    let (after, after_refused, direct) = launch_day(true).await;
    println!(
        "launch day behind caddy: {before}/200 reached a game without trusted_proxies, {after}/200 with \
         trusted_proxies = [\"127.0.0.1/32\"]; a direct client forging X-Forwarded-For entered {direct}/40 \
         (its own budget is 30)"
    );
    if let Some(e) = before_refused.first() {
        println!("  without: first refusal: {e}");
    }
    assert!(
        before < 200,
        "without trusting the proxy, its one address's budget shows"
    );
    assert_eq!(after, 200, "refused: {after_refused:?}");
    assert_eq!(
        direct, 30,
        "forged headers from an untrusted peer give nothing"
    );
}
