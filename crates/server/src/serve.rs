//! The accept loop: HTTP/1.1 connections with the limits that keep one client from taking the
//! server down (docs/server-config.md, `[net]`).
//!
//! `axum::serve` cannot set hyper's header-read timeout, so connections are served here with
//! hyper's `http1::Builder` directly: `header_read_timeout` (with a tokio timer) closes a socket
//! that has not sent a whole request head in time. hyper arms that timer whenever it waits for a
//! head, so the same limit closes idle keep-alive sockets before any upgrade and slow-header
//! ("slowloris") senders. A tower `Timeout` layer would not do: it starts only once a request has
//! been parsed, which is exactly what these clients never let happen.
//!
//! A handshake deadline bounds the time from `accept` to the first whole request head (for a
//! websocket, its upgrade request), whatever the client sends meanwhile: the header-read timeout
//! is armed anew for every head, the deadline runs once from the accept.
//!
//! On top: a per-IP connection limit and a global one (below the open-file limit, so `accept`
//! never runs out of descriptors and `/healthz` keeps answering), a per-IP token bucket on
//! requests (429 beyond it), a back-off when `accept` fails, and the open-file soft limit raised
//! to the hard limit at start. A websocket keeps its connection's slot until it closes. When the
//! global limit is reached, the oldest connection that has not yet sent a request head
//! ([`Unheaded`]) is closed to make room, so silent sockets cannot lock out clients that speak.

use crate::client_addr::{BadForwarded, ClientAddr, TrustedProxies};
use crate::head_budget::{Counted, HeadBudget, HeadState};
use crate::limiter::Limiter;
use crate::metrics::LogLimiter;
use crate::slow_body::TimedBody;
use axum::extract::ConnectInfo;
use axum::http::{header, HeaderValue, Request, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::collections::HashMap;
use std::convert::Infallible;
use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::net::{TcpListener, TcpStream};
use tower::ServiceExt;

/// What the accept loop enforces.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Time a connection has to send a whole request head (also the idle keep-alive limit).
    pub header_read_timeout: Duration,
    /// Time from `accept` to the connection's first whole request head (a websocket's upgrade request).
    pub handshake_timeout: Duration,
    /// Open connections (websockets included) from one IP address.
    pub per_ip: usize,
    /// Open connections in all.
    pub total: usize,
    /// Sustained requests per second from one IP address.
    pub rate_per_s: f64,
    /// Requests one IP address may make in a burst.
    pub burst: f64,
    /// Time a request body has, from its head, to arrive completely (then 408).
    pub body_timeout: Duration,
    /// Least rate, after the first [`BODY_GRACE`], at which a body must arrive (then 408).
    pub body_min_bytes_per_s: u64,
    /// Largest request head of one connection (hyper's read buffer; larger heads get 431).
    pub max_head_bytes: usize,
    /// Bytes all connections together may hold in unfinished request heads.
    pub pending_head_bytes: usize,
    /// Peers whose forwarding headers name the client ([`crate::client_addr`]).
    pub trusted: TrustedProxies,
    /// The participant pages' CSP `frame-ancestors` sources (`'none'` when empty).
    pub frame_ancestors: String,
}

impl Limits {
    /// The limits the config asks for, with `total` connections in all.
    pub fn from_config(config: &crate::ServerConfig, total: usize) -> Limits {
        let net = &config.net;
        let ancestors = &config.server.frame_ancestors;
        Limits {
            header_read_timeout: net.header_read_timeout(),
            handshake_timeout: net.handshake_timeout(),
            per_ip: net.max_connections_per_ip,
            total,
            rate_per_s: f64::from(net.requests_per_ip_per_s),
            burst: f64::from(net.request_burst),
            body_timeout: net.body_timeout(),
            body_min_bytes_per_s: net.body_min_bytes_per_s,
            max_head_bytes: net.max_head_bytes,
            pending_head_bytes: net.pending_head_bytes,
            // Validated with the config.
            trusted: TrustedProxies::parse(&net.trusted_proxies).unwrap_or_default(),
            frame_ancestors: if ancestors.is_empty() {
                "'none'".to_string()
            } else {
                ancestors.join(" ")
            },
        }
    }
}

/// How long a request body may take before the minimum rate applies.
pub const BODY_GRACE: Duration = Duration::from_secs(1);

/// Open connections by IP address, with both limits.
#[derive(Debug)]
pub struct Slots {
    limits: Limits,
    open: Mutex<(usize, HashMap<IpAddr, usize>)>,
}

/// One open connection's place; freed when the last holder (the connection, its websocket) drops.
#[derive(Debug)]
pub struct ConnSlot {
    /// The address it counts under (`None`: a trusted proxy's connection, counted in all only).
    ip: Option<IpAddr>,
    /// Whether it counts in the limit in all (a connection does; a client's request through a
    /// trusted proxy does not, its proxy's connection already does).
    total: bool,
    slots: Arc<Slots>,
}

impl Slots {
    /// No connections yet.
    pub fn new(limits: Limits) -> Arc<Slots> {
        Arc::new(Slots {
            limits,
            open: Mutex::new((0, HashMap::new())),
        })
    }

    /// A place for a connection from `ip`, or which limit is reached.
    pub fn take(self: &Arc<Self>, ip: IpAddr) -> Result<Arc<ConnSlot>, Full> {
        self.take_with(ip, false)
    }

    /// A place for a connection from `ip` beyond the limit in all (one that evicted another
    /// connection, whose place is about to be freed); the per-address limit still holds.
    pub fn take_over(self: &Arc<Self>, ip: IpAddr) -> Result<Arc<ConnSlot>, Full> {
        self.take_with(ip, true)
    }

    /// A place in all for a connection from trusted proxy: its requests are counted under their
    /// clients' addresses ([`Slots::take_client`]), not the proxy's.
    pub fn take_proxied(self: &Arc<Self>, over: bool) -> Result<Arc<ConnSlot>, Full> {
        self.take_inner(None, true, over)
    }

    /// A place under client `ip`'s per-address limit for one request that came through a trusted
    /// proxy (and its websocket, if it becomes one); not counted in all.
    pub fn take_client(self: &Arc<Self>, ip: IpAddr) -> Result<Arc<ConnSlot>, Full> {
        self.take_inner(Some(ip), false, true)
    }

    fn take_with(self: &Arc<Self>, ip: IpAddr, over: bool) -> Result<Arc<ConnSlot>, Full> {
        self.take_inner(Some(ip), true, over)
    }

    fn take_inner(
        self: &Arc<Self>,
        ip: Option<IpAddr>,
        total: bool,
        over: bool,
    ) -> Result<Arc<ConnSlot>, Full> {
        let mut open = self.open.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(ip) = ip {
            let n = open.1.get(&ip).copied().unwrap_or(0);
            if n >= self.limits.per_ip {
                return Err(Full::Address);
            }
        }
        if total && open.0 >= self.limits.total && !over {
            return Err(Full::Total);
        }
        if let Some(ip) = ip {
            *open.1.entry(ip).or_insert(0) += 1;
        }
        if total {
            open.0 += 1;
        }
        Ok(Arc::new(ConnSlot {
            ip,
            total,
            slots: Arc::clone(self),
        }))
    }

    /// Places taken under `ip`'s per-address limit now.
    pub fn open_from(&self, ip: IpAddr) -> usize {
        let open = self.open.lock().unwrap_or_else(|p| p.into_inner());
        open.1.get(&ip).copied().unwrap_or(0)
    }

    /// Connections open now.
    pub fn open(&self) -> usize {
        self.open.lock().unwrap_or_else(|p| p.into_inner()).0
    }
}

/// Which connection limit refused a connection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Full {
    /// The address has `per_ip` connections open.
    Address,
    /// The server has `total` connections open.
    Total,
}

/// Connections that have not yet sent a whole request head, oldest first. When every place is
/// taken, the oldest of them gives its place to the newcomer: a socket that has said nothing is the
/// cheapest to drop, and a flood of them cannot keep out a client that speaks (`/healthz`, a
/// participant). Each entry is a signal its connection's task waits on.
#[derive(Debug, Default)]
pub struct Unheaded {
    inner: Mutex<(
        u64,
        std::collections::BTreeMap<u64, Arc<tokio::sync::Notify>>,
    )>,
}

impl Unheaded {
    /// Registers a new connection; returns its id and the signal that evicts it.
    pub fn add(&self) -> (u64, Arc<tokio::sync::Notify>) {
        let mut inner = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let id = inner.0;
        inner.0 += 1;
        let evict = Arc::new(tokio::sync::Notify::new());
        inner.1.insert(id, Arc::clone(&evict));
        (id, evict)
    }

    /// Connection `id` sent a request head or ended: it can no longer be evicted.
    pub fn remove(&self, id: u64) {
        self.inner
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .1
            .remove(&id);
    }

    /// Signals the oldest connection still without a request head to close; false if there is none.
    pub fn evict_oldest(&self) -> bool {
        let oldest = self
            .inner
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .1
            .pop_first();
        oldest.map(|(_, evict)| evict.notify_one()).is_some()
    }
}

impl Drop for ConnSlot {
    fn drop(&mut self) {
        let mut open = self.slots.open.lock().unwrap_or_else(|p| p.into_inner());
        if self.total {
            open.0 = open.0.saturating_sub(1);
        }
        if let Some(ip) = self.ip {
            if let Some(n) = open.1.get_mut(&ip) {
                *n -= 1;
                if *n == 0 {
                    open.1.remove(&ip);
                }
            }
        }
    }
}

/// Raises the open-file soft limit to the hard limit (at most 2^20) and logs it; returns the soft
/// limit now in force (`None` where there is no such limit).
#[cfg(unix)]
pub fn raise_fd_limit() -> Option<u64> {
    use rustix::process::{getrlimit, setrlimit, Resource, Rlimit};
    let l = getrlimit(Resource::Nofile);
    let hard = l.maximum.unwrap_or(1 << 20).min(1 << 20);
    let soft = l.current.unwrap_or(hard);
    if soft >= hard {
        tracing::info!("open-file limit: {soft} (the hard limit)");
        return Some(soft);
    }
    match setrlimit(
        Resource::Nofile,
        Rlimit {
            current: Some(hard),
            maximum: l.maximum,
        },
    ) {
        Ok(()) => {
            tracing::info!("open-file limit raised from {soft} to the hard limit {hard}");
            Some(hard)
        }
        Err(e) => {
            tracing::warn!("open-file limit stays at {soft}: raising it to {hard} failed: {e}");
            Some(soft)
        }
    }
}

/// Without rlimits there is nothing to raise.
#[cfg(not(unix))]
pub fn raise_fd_limit() -> Option<u64> {
    None
}

/// Connections to allow in all under an open-file limit of `fds`: a reserve stays for game logs
/// (`max_games`), the listener and the study's files.
pub fn total_for(fds: Option<u64>, max_games: usize) -> usize {
    match fds {
        Some(n) => (n as usize)
            .saturating_sub(max_games.min(n as usize / 2) + 64)
            .max(16),
        None => 100_000,
    }
}

/// Where connections come from: a TCP listener (or a stand-in that fails, in tests).
pub trait Acceptor: Send {
    /// The next connection and its peer address.
    fn accept(&mut self) -> impl Future<Output = std::io::Result<(TcpStream, SocketAddr)>> + Send;
}

impl Acceptor for TcpListener {
    async fn accept(&mut self) -> std::io::Result<(TcpStream, SocketAddr)> {
        TcpListener::accept(self).await
    }
}

/// The wait after a failed `accept`: 5 ms doubling to 1 s, back to none after a success.
#[derive(Debug, Default)]
pub struct Backoff(Duration);

impl Backoff {
    /// Shortest wait after a failure.
    pub const MIN: Duration = Duration::from_millis(5);
    /// Longest wait after a failure.
    pub const MAX: Duration = Duration::from_secs(1);

    /// The wait after one more failure.
    pub fn failed(&mut self) -> Duration {
        self.0 = (self.0 * 2).clamp(Self::MIN, Self::MAX);
        self.0
    }

    /// A success: the next failure waits the shortest time again.
    pub fn reset(&mut self) {
        self.0 = Duration::ZERO;
    }
}

fn too_many() -> Response {
    let body = axum::Json(serde_json::json!({
        "error": "rate_limited",
        "message": "too many requests from your address; wait a moment (net.requests_per_ip_per_s)",
    }));
    (StatusCode::TOO_MANY_REQUESTS, [("retry-after", "1")], body).into_response()
}

fn too_many_connections() -> Response {
    let body = axum::Json(serde_json::json!({
        "error": "too_many_connections",
        "message": "too many open connections from your address (net.max_connections_per_ip)",
    }));
    (StatusCode::TOO_MANY_REQUESTS, [("retry-after", "1")], body).into_response()
}

fn bad_forwarded(e: &BadForwarded) -> Response {
    let body = axum::Json(serde_json::json!({"error": "bad_forwarded", "message": e.to_string()}));
    (StatusCode::BAD_REQUEST, body).into_response()
}

fn late_body() -> Response {
    let body = axum::Json(serde_json::json!({
        "error": "body_timeout",
        "message": crate::slow_body::LateBody.to_string(),
    }));
    (StatusCode::REQUEST_TIMEOUT, body).into_response()
}

/// What a connection's requests share.
struct Shared {
    router: Router,
    limits: Limits,
    slots: Arc<Slots>,
    rate: Limiter,
}

/// Serves one request: resolves its client, applies the per-address limits, times its body,
/// and adds the security headers.
async fn request(
    shared: &Shared,
    peer: SocketAddr,
    conn_slot: &Arc<ConnSlot>,
    mut req: Request<Incoming>,
) -> Response {
    let path = req.uri().path().to_string();
    let limits = &shared.limits;
    let proxied = limits.trusted.trusts(peer.ip());
    let mut response = match limits.trusted.client(peer.ip(), req.headers()) {
        Err(e) => bad_forwarded(&e),
        Ok(client) => {
            let slot = if proxied {
                shared.slots.take_client(client).ok()
            } else {
                Some(Arc::clone(conn_slot))
            };
            match slot {
                None => too_many_connections(),
                Some(_) if !shared.rate.allow(client, Instant::now()) => too_many(),
                Some(slot) => {
                    req.extensions_mut().insert(ConnectInfo(peer));
                    req.extensions_mut().insert(ClientAddr(client));
                    req.extensions_mut().insert(slot);
                    let (req, watch) = {
                        let (parts, body) = req.into_parts();
                        let (body, watch) =
                            TimedBody::new(body, limits.body_timeout, limits.body_min_bytes_per_s);
                        (Request::from_parts(parts, body), watch)
                    };
                    let response = match shared.router.clone().oneshot(req).await {
                        Ok(r) => r,
                        Err(e) => match e {},
                    };
                    if watch.late() {
                        let mut r = late_body();
                        r.headers_mut()
                            .insert(header::CONNECTION, HeaderValue::from_static("close"));
                        r
                    } else if !watch.done() && response.status() != StatusCode::SWITCHING_PROTOCOLS
                    {
                        // The handler left the body unread: hyper would have to read it, with no
                        // timer, before the next request; close instead.
                        let mut r = response;
                        r.headers_mut()
                            .insert(header::CONNECTION, HeaderValue::from_static("close"));
                        r
                    } else {
                        response
                    }
                }
            }
        }
    };
    if response.status() != StatusCode::SWITCHING_PROTOCOLS {
        crate::security_headers::add(response.headers_mut(), &path, &limits.frame_ancestors);
    }
    response
}

/// Serves `router` on `listener` until `stop` resolves, then lets open connections finish
/// (websockets end with their games) for at most `drain`.
pub async fn serve(
    listener: impl Acceptor,
    router: Router,
    slots: Arc<Slots>,
    stop: impl std::future::Future<Output = ()>,
    drain: Duration,
) -> std::io::Result<()> {
    let heads = HeadBudget::new(slots.limits.pending_head_bytes);
    serve_with(listener, router, slots, heads, stop, drain).await
}

/// [`serve`] with the head budget given (a test reads it).
pub async fn serve_with(
    mut listener: impl Acceptor,
    router: Router,
    slots: Arc<Slots>,
    heads: Arc<HeadBudget>,
    stop: impl std::future::Future<Output = ()>,
    drain: Duration,
) -> std::io::Result<()> {
    let limits = slots.limits.clone();
    let shared = Arc::new(Shared {
        router,
        limits: limits.clone(),
        slots: Arc::clone(&slots),
        rate: Limiter::new(limits.rate_per_s, limits.burst),
    });
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut conns = tokio::task::JoinSet::new();
    let accept_log = LogLimiter::default();
    let refused_log = LogLimiter::default();
    let mut backoff = Backoff::default();
    let unheaded = Arc::new(Unheaded::default());
    tokio::pin!(stop);
    loop {
        while conns.try_join_next().is_some() {}
        let (stream, peer) = tokio::select! {
            biased;
            _ = &mut stop => break,
            r = listener.accept() => match r {
                Ok(c) => c,
                Err(e) => {
                    // Out of descriptors (EMFILE) or the like: wait, so the loop does not spin,
                    // and try again; open connections finish and free theirs meanwhile.
                    let wait = backoff.failed();
                    if let Some(quiet) = accept_log.allow() {
                        tracing::warn!("accept error: {e}; retrying in {wait:?} ({quiet} more since the last line)");
                    }
                    tokio::time::sleep(wait).await;
                    continue;
                }
            },
        };
        backoff.reset();
        // A trusted proxy's connection counts in all; its requests count under their clients.
        let proxied = limits.trusted.trusts(peer.ip());
        let take = |over: bool| {
            if proxied {
                slots.take_proxied(over)
            } else if over {
                slots.take_over(peer.ip())
            } else {
                slots.take(peer.ip())
            }
        };
        let taken = match take(false) {
            Err(Full::Total) if unheaded.evict_oldest() => take(true),
            other => other,
        };
        let Ok(slot) = taken else {
            if let Some(quiet) = refused_log.allow() {
                tracing::warn!(
                    "refusing a connection from {}: connection limit ({} per address, {} in all; {quiet} more since the last line)",
                    peer.ip(),
                    limits.per_ip,
                    limits.total
                );
            }
            drop(stream);
            continue;
        };
        let _ = stream.set_nodelay(true);
        let shared = Arc::clone(&shared);
        let mut stop_rx = stop_rx.clone();
        let timeout = limits.header_read_timeout;
        let handshake = limits.handshake_timeout;
        let max_head = limits.max_head_bytes;
        let unheaded = Arc::clone(&unheaded);
        let (id, evicted) = unheaded.add();
        let head = HeadState::new(Arc::clone(&heads));
        conns.spawn(async move {
            let conn_slot = Arc::clone(&slot);
            let headed = Arc::new(tokio::sync::Notify::new());
            let first = Arc::clone(&headed);
            let spoke = Arc::clone(&unheaded);
            let counted = Counted::new(stream, Arc::clone(&head));
            let svc = hyper::service::service_fn(move |req: Request<Incoming>| {
                let shared = Arc::clone(&shared);
                let slot = Arc::clone(&conn_slot);
                let head = Arc::clone(&head);
                // A whole request head has arrived: the deadline is met (a slow handler, e.g. a
                // study save under load, is not cut off by it), and the connection keeps its place.
                headed.notify_one();
                spoke.remove(id);
                head.headed();
                async move {
                    let response = request(&shared, peer, &slot, req).await;
                    if response.status() != StatusCode::SWITCHING_PROTOCOLS {
                        head.next_head();
                    }
                    Ok::<_, Infallible>(response)
                }
            });
            // Ends (dropping the connection) only if no request head arrived in time.
            let deadline = async {
                if tokio::time::timeout(handshake, first.notified())
                    .await
                    .is_ok()
                {
                    std::future::pending::<()>().await;
                }
            };
            let mut builder = hyper::server::conn::http1::Builder::new();
            builder
                .timer(TokioTimer::new())
                .header_read_timeout(timeout)
                .max_buf_size(max_head);
            let conn = builder
                .serve_connection(TokioIo::new(counted), svc)
                .with_upgrades();
            tokio::pin!(conn);
            tokio::select! {
                _ = conn.as_mut() => {}
                _ = deadline => {}
                _ = evicted.notified() => {}
                _ = async { drop(stop_rx.wait_for(|s| *s).await) } => {
                    conn.as_mut().graceful_shutdown();
                    let _ = tokio::time::timeout(drain, conn).await;
                }
            }
            unheaded.remove(id);
            drop(slot);
        });
    }
    drop(listener);
    stop_tx.send_replace(true);
    let _ = tokio::time::timeout(drain, async { while conns.join_next().await.is_some() {} }).await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(per_ip: usize, total: usize) -> Limits {
        Limits {
            header_read_timeout: Duration::from_secs(1),
            handshake_timeout: Duration::from_secs(1),
            per_ip,
            total,
            rate_per_s: 1.0,
            burst: 3.0,
            body_timeout: Duration::from_secs(10),
            body_min_bytes_per_s: 500,
            max_head_bytes: 65_536,
            pending_head_bytes: 1 << 20,
            trusted: TrustedProxies::default(),
            frame_ancestors: "'none'".into(),
        }
    }

    #[test]
    fn slots_count_by_address_and_in_all() {
        let s = Slots::new(limits(2, 3));
        let a: IpAddr = "10.0.0.1".parse().unwrap();
        let b: IpAddr = "10.0.0.2".parse().unwrap();
        let a1 = s.take(a).unwrap();
        let _a2 = s.take(a).unwrap();
        assert_eq!(s.take(a).err(), Some(Full::Address), "per address");
        let _b1 = s.take(b).unwrap();
        assert_eq!(s.take(b).err(), Some(Full::Total), "in all");
        let over = s
            .take_over(b)
            .expect("past the limit in all, for an eviction");
        assert_eq!(s.open(), 4);
        drop(over);
        assert_eq!(
            s.take_over(a).err(),
            Some(Full::Address),
            "never past the address's"
        );
        drop(a1);
        let _b2 = s.take(b).unwrap();
        assert_eq!(s.open(), 3);
    }

    /// Behind a trusted proxy, the proxy's connections count in all only and each request counts
    /// under its client's address.
    #[test]
    fn proxied_connections_count_in_all_and_requests_by_client() {
        let s = Slots::new(limits(2, 3));
        let c: IpAddr = "203.0.113.1".parse().unwrap();
        let conns: Vec<_> = (0..3).map(|_| s.take_proxied(false).unwrap()).collect();
        assert_eq!(s.take_proxied(false).err(), Some(Full::Total));
        let r1 = s.take_client(c).unwrap();
        let _r2 = s.take_client(c).unwrap();
        assert_eq!(s.take_client(c).err(), Some(Full::Address), "per client");
        assert!(s.take_client("203.0.113.2".parse().unwrap()).is_ok());
        assert_eq!(s.open(), 3, "requests do not count in all");
        assert_eq!(s.open_from(c), 2);
        drop(r1);
        assert_eq!(s.open_from(c), 1);
        drop(conns);
        assert_eq!(s.open(), 0);
    }

    /// `GET /healthz` on a new connection: the whole response, or what came before it was closed.
    async fn healthz(addr: SocketAddr) -> String {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let mut s = TcpStream::connect(addr).await.unwrap();
        s.write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n")
            .await
            .unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out).await;
        out
    }

    /// Every place taken by sockets that never speak: a client that sends a request still gets an
    /// answer, because the oldest silent socket gives up its place (before, it was refused until a
    /// silent socket's handshake deadline passed).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn silent_sockets_give_their_places_to_a_client_that_speaks() {
        use tokio::io::AsyncReadExt;
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let router = Router::new().route("/healthz", axum::routing::get(|| async { "ok" }));
        let mut l = limits(100, 4);
        l.handshake_timeout = Duration::from_secs(30);
        l.header_read_timeout = Duration::from_secs(30);
        let slots = Slots::new(l);
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let server = tokio::spawn(serve(
            listener,
            router,
            Arc::clone(&slots),
            async move { drop(stop_rx.await) },
            Duration::from_millis(100),
        ));
        // Waits until `n` places are taken (`what` says what that means if it never happens).
        let open = |slots: Arc<Slots>, n: usize, what: &'static str| async move {
            let t = Instant::now();
            while slots.open() != n {
                assert!(t.elapsed() < Duration::from_secs(10), "{what}");
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
        };
        let mut silent = Vec::new();
        for _ in 0..4 {
            silent.push(TcpStream::connect(addr).await.unwrap());
        }
        for round in 0..3 {
            // Full again: the answered client's place was freed, a new silent socket takes it.
            if round > 0 {
                silent.push(TcpStream::connect(addr).await.unwrap());
            }
            open(Arc::clone(&slots), 4, "the silent sockets were accepted").await;
            let got = tokio::time::timeout(Duration::from_secs(3), healthz(addr))
                .await
                .expect("an answer in time");
            assert!(got.starts_with("HTTP/1.1 200"), "round {round}: {got:?}");
            // The answered client's place is freed before the next silent socket comes (else that
            // one would take a silent socket's place, not the freed one).
            open(
                Arc::clone(&slots),
                3,
                "the answered client's place was freed",
            )
            .await;
        }
        // The three oldest silent sockets were closed by the server; the four newest still wait.
        for (i, s) in silent.iter_mut().enumerate() {
            let mut buf = [0u8; 1];
            let r = tokio::time::timeout(Duration::from_millis(300), s.read(&mut buf)).await;
            match i {
                0..=2 => assert!(
                    matches!(r, Ok(Ok(0)) | Ok(Err(_))),
                    "socket {i} closed: {r:?}"
                ),
                _ => assert!(r.is_err(), "socket {i} is still open: {r:?}"),
            }
        }
        stop_tx.send(()).unwrap();
        server.await.unwrap().unwrap();
    }

    /// Issue 22: unfinished heads held memory without a bound in all (200 of 390 KB took the RSS
    /// from 15 to 93 MB). Twenty connections each send 12 KB of a head and stop: the bytes held
    /// never pass the 64 KiB budget, the connections that would pass it are closed, a small
    /// request is still answered, and the bytes are given back as connections end.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn unfinished_heads_share_one_budget() {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let router = Router::new().route("/healthz", axum::routing::get(|| async { "ok" }));
        let mut l = limits(100, 100);
        l.handshake_timeout = Duration::from_secs(30);
        l.header_read_timeout = Duration::from_secs(30);
        l.max_head_bytes = 16 * 1024;
        let budget = HeadBudget::new(64 * 1024);
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let server = tokio::spawn(serve_with(
            listener,
            router,
            Slots::new(l),
            Arc::clone(&budget),
            async move { drop(stop_rx.await) },
            Duration::from_millis(100),
        ));
        let mut held = Vec::new();
        let part = format!(
            "GET / HTTP/1.1\r\nhost: x\r\nx-pad: {}",
            "a".repeat(12 * 1024)
        );
        for _ in 0..20 {
            let mut s = TcpStream::connect(addr).await.unwrap();
            let _ = s.write_all(part.as_bytes()).await;
            held.push(s);
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let mut closed = 0;
        for s in held.iter_mut() {
            let mut buf = [0u8; 64];
            match tokio::time::timeout(Duration::from_millis(300), s.read(&mut buf)).await {
                Ok(Ok(0)) | Ok(Err(_)) => closed += 1,
                _ => {}
            }
        }
        assert!(budget.peak() <= 64 * 1024, "peak {} bytes", budget.peak());
        assert!(closed >= 10, "{closed} of 20 closed");
        assert!(closed < 20, "the first ones fit in the budget");
        let got = tokio::time::timeout(Duration::from_secs(3), healthz(addr))
            .await
            .expect("an answer");
        assert!(got.starts_with("HTTP/1.1 200"), "{got}");
        drop(held);
        let t = Instant::now();
        while budget.held() != 0 {
            assert!(
                t.elapsed() < Duration::from_secs(10),
                "{} held",
                budget.held()
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        stop_tx.send(()).unwrap();
        server.await.unwrap().unwrap();
    }

    /// Fails `accept` with EMFILE until `until`, counting the calls, then accepts for real.
    struct Failing {
        real: TcpListener,
        until: Instant,
        calls: Arc<std::sync::atomic::AtomicUsize>,
    }

    impl Acceptor for Failing {
        async fn accept(&mut self) -> std::io::Result<(TcpStream, SocketAddr)> {
            if Instant::now() < self.until {
                self.calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                return Err(std::io::Error::from_raw_os_error(24)); // EMFILE
            }
            self.real.accept().await
        }
    }

    #[test]
    fn the_backoff_doubles_to_a_second_and_resets() {
        let mut b = Backoff::default();
        let waits: Vec<u64> = (0..10).map(|_| b.failed().as_millis() as u64).collect();
        assert_eq!(waits, [5, 10, 20, 40, 80, 160, 320, 640, 1000, 1000]);
        b.reset();
        assert_eq!(b.failed(), Backoff::MIN);
    }

    /// A loop that retried at once would call `accept` millions of times in 400 ms (the fake
    /// fails without waiting); backing off from 5 ms it calls it about 7 times, then serves.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn failing_accepts_back_off_and_then_serve() {
        let real = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = real.local_addr().unwrap();
        let calls = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let failing = Failing {
            real,
            until: Instant::now() + Duration::from_millis(400),
            calls: Arc::clone(&calls),
        };
        let router = Router::new().route("/healthz", axum::routing::get(|| async { "ok" }));
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let server = tokio::spawn(serve(
            failing,
            router,
            Slots::new(limits(8, 8)),
            async move { drop(stop_rx.await) },
            Duration::from_millis(100),
        ));
        tokio::time::sleep(Duration::from_millis(400)).await;
        let n = calls.load(std::sync::atomic::Ordering::SeqCst);
        assert!(
            (3..=12).contains(&n),
            "{n} accept calls in 400 ms of EMFILE (backing off from 5 ms gives about 7)"
        );
        // The loop recovers: the next connection is served, within the last wait (<= 640 ms).
        let got = tokio::time::timeout(Duration::from_secs(3), healthz(addr))
            .await
            .expect("healthz answered after the accept errors stopped");
        assert!(got.starts_with("HTTP/1.1 200"), "{got}");
        stop_tx.send(()).unwrap();
        server.await.unwrap().unwrap();
    }
}
