//! The HTTP face: routes, shared application state, starting and stopping the server.
//!
//! Routes: `POST /api/session`, `GET /ws`, `GET /healthz`, `GET /metrics`, and the browser client for
//! everything else. [`router`] returns a plain axum `Router` so a study layer can `merge` its own pages
//! (consent, survey, admin) next to these.

use crate::config::{ConfigError, ServerConfig};
use crate::game::GameEnv;
use crate::metrics::Metrics;
use crate::registry::{GameSource, OneGame, Registry, RegistryError};
use crate::spec::GameSpec;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde_json::{json, Value};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tower_http::services::ServeDir;

mod assets {
    include!(concat!(env!("OUT_DIR"), "/web_assets.rs"));
}

/// Everything the handlers share.
pub struct App {
    /// The validated configuration.
    pub config: ServerConfig,
    /// Sessions and their games.
    pub registry: Registry,
    /// Which game a connecting session plays.
    pub source: Arc<dyn GameSource>,
    /// Server counters.
    pub metrics: Arc<Metrics>,
    /// Whether `POST /api/session` makes sessions (off under a study unless configured).
    pub plain_sessions: std::sync::atomic::AtomicBool,
    /// Whether a request carries the admin's credentials (set by a study server; `/metrics`).
    pub admin_check: std::sync::OnceLock<AdminCheck>,
    stop: watch::Sender<bool>,
}

/// A test of a request's headers for the admin's credentials.
pub type AdminCheck = Box<dyn Fn(&axum::http::HeaderMap) -> bool + Send + Sync>;

impl App {
    /// Application state for `config`, with games from `source`; creates `<data>/games`.
    pub fn new(config: ServerConfig, source: Arc<dyn GameSource>) -> Result<Arc<App>, ConfigError> {
        let games_dir = config.server.data.join("games");
        std::fs::create_dir_all(&games_dir).map_err(|e| {
            ConfigError::invalid(
                "server.data",
                format!("cannot create {}: {e}", games_dir.display()),
            )
        })?;
        let metrics = Arc::new(Metrics::default());
        let (stop, shutdown) = watch::channel(false);
        let env = GameEnv {
            games_dir,
            metrics: Arc::clone(&metrics),
            shutdown,
        };
        let registry = Registry::new(env, config.server.max_games);
        registry.set_session_ttl(config.net.session_ttl());
        Ok(Arc::new(App {
            registry,
            config,
            source,
            metrics,
            plain_sessions: std::sync::atomic::AtomicBool::new(true),
            admin_check: std::sync::OnceLock::new(),
            stop,
        }))
    }

    /// Application state playing the config's `[game]` in every session.
    pub fn from_config(config: ServerConfig) -> Result<Arc<App>, ConfigError> {
        let spec = GameSpec::from_config(&config)?;
        App::new(config, Arc::new(OneGame(spec)))
    }

    /// Asks every game to end (reason `shutdown`) and the HTTP server to stop accepting.
    pub fn shutdown(&self) {
        self.stop.send_replace(true);
    }

    async fn stopped(&self) {
        let mut rx = self.stop.subscribe();
        let _ = rx.wait_for(|s| *s).await;
    }
}

/// Where the browser client comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum WebRoot {
    /// Files on disk, served by `ServeDir`.
    Dir(PathBuf),
    /// The copy embedded at build time.
    Embedded,
}

impl WebRoot {
    /// `server.web` if set (it must exist), else `./web` if it exists, else the embedded copy.
    pub fn resolve(config: &ServerConfig) -> Result<WebRoot, ConfigError> {
        match &config.server.web {
            Some(dir) if dir.is_dir() => Ok(WebRoot::Dir(dir.clone())),
            Some(dir) => Err(ConfigError::invalid(
                "server.web",
                format!("{} is not a directory", dir.display()),
            )),
            None if std::path::Path::new("web/index.html").is_file() => {
                Ok(WebRoot::Dir("web".into()))
            }
            None => Ok(WebRoot::Embedded),
        }
    }
}

/// All routes of the server.
pub fn router(app: Arc<App>, web: WebRoot) -> Router {
    let api = Router::new()
        .route("/api/session", post(create_session))
        .route("/ws", get(crate::ws::upgrade))
        .route("/healthz", get(healthz))
        .route("/metrics", get(metrics))
        .layer(DefaultBodyLimit::max(4096))
        .with_state(app);
    match web {
        WebRoot::Dir(dir) => {
            api.fallback_service(ServeDir::new(dir).append_index_html_on_directories(true))
        }
        WebRoot::Embedded => api.fallback(embedded),
    }
}

async fn create_session(State(app): State<Arc<App>>, body: axum::body::Bytes) -> Response {
    if !app
        .plain_sessions
        .load(std::sync::atomic::Ordering::Relaxed)
    {
        return error(
            StatusCode::NOT_FOUND,
            "no_plain_games",
            "this server runs a study: open the study link you were given (server.plain_games_in_study)",
        );
    }
    let participant = if body.iter().all(u8::is_ascii_whitespace) {
        None
    } else {
        let v: Value = match serde_json::from_slice(&body) {
            Ok(v) => v,
            Err(e) => {
                return error(
                    StatusCode::BAD_REQUEST,
                    "bad_json",
                    &format!("body is not JSON: {e}"),
                )
            }
        };
        match v.get("participant") {
            None | Some(Value::Null) => None,
            Some(Value::String(p)) if p.len() <= 128 => Some(p.clone()),
            Some(_) => {
                return error(
                    StatusCode::BAD_REQUEST,
                    "bad_participant",
                    "`participant` must be a string of at most 128 bytes",
                )
            }
        }
    };
    match app.registry.create_session(participant) {
        Ok(token) => Json(json!({"token": token})).into_response(),
        Err(e @ RegistryError::Full(_)) => error(
            StatusCode::SERVICE_UNAVAILABLE,
            "server_full",
            &e.to_string(),
        ),
        Err(e) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            "server_error",
            &report::Chain(&e).to_string(),
        ),
    }
}

fn error(status: StatusCode, code: &str, message: &str) -> Response {
    (status, Json(json!({"error": code, "message": message}))).into_response()
}

async fn healthz(State(app): State<Arc<App>>) -> Json<Value> {
    Json(json!({"status": "ok", "games_active": app.registry.active_games()}))
}

/// `GET /metrics`, for whom `server.metrics` allows: with `loopback`, a request whose TCP peer and
/// client are loopback addresses and that carries no forwarding header (so not one relayed by a
/// local proxy), or one with the admin token; with `admin`, only the latter.
async fn metrics(
    State(app): State<Arc<App>>,
    peer: Option<axum::Extension<axum::extract::ConnectInfo<SocketAddr>>>,
    client: Option<axum::Extension<crate::ClientAddr>>,
    headers: axum::http::HeaderMap,
) -> Response {
    use crate::config::MetricsAccess;
    let admin = app.admin_check.get().is_some_and(|check| check(&headers));
    let local = || {
        let peer_local = peer.as_ref().is_some_and(|p| p.0 .0.ip().is_loopback());
        let client_local = client.as_ref().is_some_and(|c| c.0 .0.is_loopback());
        let forwarded = headers.contains_key("x-forwarded-for")
            || headers.contains_key(header::FORWARDED)
            || headers.contains_key("x-real-ip");
        peer_local && client_local && !forwarded
    };
    let allowed = match app.config.server.metrics {
        MetricsAccess::Open => true,
        MetricsAccess::Loopback => admin || local(),
        MetricsAccess::Admin => admin,
    };
    if allowed {
        Json(app.metrics.to_json()).into_response()
    } else {
        error(
            StatusCode::FORBIDDEN,
            "metrics_forbidden",
            "the metrics are for the operator: from this host, or with the admin token (server.metrics)",
        )
    }
}

async fn embedded(uri: Uri) -> Response {
    let path = uri.path().trim_start_matches('/');
    let path = if path.is_empty() || path.ends_with('/') {
        format!("{path}index.html")
    } else {
        path.to_string()
    };
    match assets::FILES.iter().find(|(p, _)| *p == path) {
        Some((p, bytes)) => ([(header::CONTENT_TYPE, mime(p))], *bytes).into_response(),
        None => (StatusCode::NOT_FOUND, "not found").into_response(),
    }
}

fn mime(path: &str) -> &'static str {
    match path.rsplit('.').next().unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ico" => "image/x-icon",
        _ => "application/octet-stream",
    }
}

/// A server listening in the background.
pub struct RunningServer {
    /// The bound address (useful with port 0).
    pub addr: SocketAddr,
    /// The application state.
    pub app: Arc<App>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl RunningServer {
    /// Ends every game with reason `shutdown`, waits for their end records, stops serving.
    pub async fn stop(self) -> std::io::Result<()> {
        self.app.shutdown();
        self.wait().await
    }

    /// Waits until the server has stopped (after [`App::shutdown`], e.g. from a signal handler).
    pub async fn wait(self) -> std::io::Result<()> {
        self.task.await.map_err(std::io::Error::other)?
    }
}

/// How long shutdown waits for games to write their end records.
const DRAIN: Duration = Duration::from_secs(10);

/// Binds `addr` and serves `router` for `app` in a background task.
pub async fn start(
    app: Arc<App>,
    router: Router,
    addr: SocketAddr,
) -> std::io::Result<RunningServer> {
    let listener = TcpListener::bind(addr).await?;
    let addr = listener.local_addr()?;
    let served = Arc::clone(&app);
    let task = tokio::spawn(async move {
        let pruner = {
            let app = Arc::clone(&served);
            tokio::spawn(async move {
                let mut every = tokio::time::interval(Duration::from_secs(5));
                loop {
                    tokio::select! {
                        _ = every.tick() => app.registry.prune(),
                        _ = app.stopped() => break,
                    }
                }
            })
        };
        let signal = {
            let app = Arc::clone(&served);
            async move { app.stopped().await }
        };
        let fds = crate::serve::raise_fd_limit();
        let limits = crate::serve::Limits::from_config(
            &served.config,
            crate::serve::total_for(fds, served.config.server.max_games),
        );
        tracing::info!(
            "connection limits: {} per address, {} in all; header read timeout {:?}, handshake deadline {:?}, body deadline {:?}; trusted proxies: {}",
            limits.per_ip,
            limits.total,
            limits.header_read_timeout,
            limits.handshake_timeout,
            limits.body_timeout,
            if served.config.net.trusted_proxies.is_empty() {
                "none".to_string()
            } else {
                served.config.net.trusted_proxies.join(", ")
            }
        );
        let slots = crate::serve::Slots::new(limits);
        let result = crate::serve::serve(listener, router, slots, signal, DRAIN).await;
        if tokio::time::timeout(DRAIN, served.registry.wait_all())
            .await
            .is_err()
        {
            tracing::error!("some games did not finish their logs within {DRAIN:?}");
        }
        pruner.abort();
        result
    });
    Ok(RunningServer { addr, app, task })
}

/// Validates `config` and starts the default server (one game per session) on `config.server.addr`.
pub async fn start_default(config: ServerConfig) -> Result<RunningServer, StartError> {
    let web = WebRoot::resolve(&config)?;
    let addr = config.server.addr;
    let app = App::from_config(config)?;
    let router = router(Arc::clone(&app), web);
    start(app, router, addr)
        .await
        .map_err(|e| StartError::Bind(addr, e))
}

/// Why the server did not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// Bad configuration.
    #[error(transparent)]
    ServerConfig(#[from] ConfigError),
    /// The address could not be bound.
    #[error("cannot listen on {0}: {1}")]
    Bind(SocketAddr, std::io::Error),
}
