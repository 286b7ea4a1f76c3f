//! The study on the game server: the participant's journey over HTTP (landing, consent,
//! instructions, the games, the survey, the completion code), the admin pages, and the glue from
//! the `study` crate's [`GameRequest`](study::GameRequest)s to this crate's games.
//!
//! The `study` crate decides what a participant does next and owns the data directory
//! (`study::Service`); this module owns only what needs HTTP and tasks: cookies, the entry
//! throttle, ordering one participant's requests, spawning and watching games.
//!
//! - [`flow`]: [`Study`], the adapter that calls the service on blocking threads.
//! - `games`: spawning a study game, watching its end; `room`: the waiting room for games of
//!   several people.
//! - the per-address budget of new participant ids is a [`crate::limiter::Limiter`] keyed by the
//!   request's [`crate::ClientAddr`].
//! - [`routes`]: the participant's JSON endpoints; [`admin`]: the admin's; [`pages`]: the
//!   study's texts and the device check's refusals (before consent, no cookie).
//! - `auth`: participant secrets and the admin token (who may see what; read it first).
//! - `tar`: the admin's data download.
//!
//! Pages are static files in `web/study/` (served like the rest of the client); `/` redirects to
//! `/study/`, and the plain single-game page stays at `/index.html` (a session made there plays the
//! server's `[game]`, as without a study).

pub mod admin;
mod auth;
pub mod flow;
mod games;
pub mod pages;
mod room;
pub mod routes;
mod tar;

pub use flow::{Study, StudyError};
pub use games::PlayTicket;
pub use room::{WaitState, WaitView};

use crate::app::{router, start, App, RunningServer, StartError, WebRoot};
use crate::config::{ConfigError, ServerConfig};
use crate::registry::{GameSource, OneGame, Session};
use crate::spec::GameSpec;
use axum::extract::DefaultBodyLimit;
use axum::Router;
use std::net::IpAddr;
use std::sync::Arc;

/// The server's game source under a study: study sessions get games only through the journey
/// (`POST /study/api/play`); any other session plays the plain `[game]`.
pub struct StudySource {
    plain: OneGame,
}

impl GameSource for StudySource {
    fn next_game(&self, session: &Session) -> Option<GameSpec> {
        let study = session
            .participant
            .as_deref()
            .is_some_and(|p| p.starts_with(flow::STUDY_LABEL));
        if study {
            None
        } else {
            self.plain.next_game(session)
        }
    }
}

/// Why a study server did not start.
#[derive(Debug, thiserror::Error)]
pub enum StudyStartError {
    /// The server configuration or its address.
    #[error(transparent)]
    Server(#[from] StartError),
    /// The study's data directory.
    #[error(transparent)]
    Store(#[from] study::StoreError),
}

impl From<ConfigError> for StudyStartError {
    fn from(e: ConfigError) -> Self {
        StudyStartError::Server(StartError::ServerConfig(e))
    }
}

/// A study server listening in the background.
pub struct StudyServer {
    /// The game server underneath.
    pub server: RunningServer,
    /// The study layer.
    pub study: Arc<Study>,
}

impl StudyServer {
    /// Stops the server, waits until every game's end is recorded, and releases the data directory.
    pub async fn stop(self) -> std::io::Result<()> {
        self.server.app.shutdown();
        self.wait().await
    }

    /// Waits until the server stops (after `App::shutdown`), then as [`StudyServer::stop`].
    pub async fn wait(self) -> std::io::Result<()> {
        let result = self.server.wait().await;
        self.study.settled().await;
        // The store's lock on the data directory goes with the last reference to the study; the
        // connection and watcher tasks drop theirs as they finish, a moment after the above.
        let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs(5);
        while Arc::strong_count(&self.study) > 1 && tokio::time::Instant::now() < deadline {
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
        if Arc::strong_count(&self.study) > 1 {
            tracing::warn!(
                "the study is still referenced after stopping; its data directory stays locked"
            );
        }
        result
    }
}

/// The client's address for the study's per-address budgets (new ids, device refusals): the
/// [`crate::ClientAddr`] the accept loop resolved (behind a trusted proxy, the forwarded client),
/// the unspecified address when unknown.
pub(crate) fn client_ip(client: Option<&crate::ClientAddr>) -> IpAddr {
    client.map_or(IpAddr::V4(std::net::Ipv4Addr::UNSPECIFIED), |c| c.0)
}

/// All routes of a study server: the study's, the admin's, and the game server's.
pub fn study_router(study: Arc<Study>, web: WebRoot) -> Router {
    let ours = routes::routes(Arc::clone(&study))
        .merge(pages::routes(Arc::clone(&study)))
        .merge(admin::routes(Arc::clone(&study)))
        .layer(DefaultBodyLimit::max(64 * 1024));
    ours.merge(router(Arc::clone(&study.app), web))
}

/// Starts the study `study` on the server configured by `config` (its `[server]` and `[net]`;
/// study data goes into `server.data`, next to `games/`). The admin token is read from the study
/// file or the environment variable it names.
pub async fn start_study(
    config: ServerConfig,
    study: study::StudyConfig,
) -> Result<StudyServer, StudyStartError> {
    config.validate()?;
    let web = WebRoot::resolve(&config)?;
    let addr = config.server.addr;
    let data = config.server.data.clone();
    let plain = OneGame(GameSpec::from_config(&config)?);
    let plain_games = config.server.plain_games_in_study;
    let open_games = (config.server.max_games / 4).max(1);
    let app = App::new(config, Arc::new(StudySource { plain }))?;
    // A study server serves the study: strangers get no sessions, or (when configured) a pool of
    // their own that never takes a participant's place.
    app.plain_sessions
        .store(plain_games, std::sync::atomic::Ordering::Relaxed);
    app.registry.set_open_games(open_games);
    let token = study.admin_token(|k| std::env::var(k).ok());
    // The study file's `admin.token` is checked for length when the file is read; the variable
    // must meet the same bar.
    if token.as_ref().is_some_and(|t| t.chars().count() < 16) {
        let var = &study.admin.token_env;
        return Err(ConfigError::invalid(
            &format!("${var} (admin.token_env)"),
            "the admin token is shorter than 16 characters, the least admin.token accepts",
        )
        .into());
    }
    // The study secret lives in the config from here on (the journey makes completion codes with
    // it); `LinksSection` never serialises or prints it.
    let mut study = study;
    let secret = study.links.resolve_secret(|k| std::env::var(k).ok());
    study
        .links
        .check_secret(secret.as_deref())
        .map_err(|e| ConfigError::invalid("links.secret", e))?;
    study.links.secret = secret.unwrap_or_default();
    // Opening reads the assignment log and cleans temp files: not on an async worker.
    let config = Arc::new(study);
    let service = tokio::task::spawn_blocking(move || study::Service::open(data, config))
        .await
        .map_err(|e| study::StoreError::Io {
            path: std::path::PathBuf::from("<data>"),
            source: std::io::Error::other(e.to_string()),
        })??;
    let study = Study::new(Arc::clone(&app), service, token);
    let routes = study_router(Arc::clone(&study), web);
    let server = start(app, routes, addr)
        .await
        .map_err(|e| StartError::Bind(addr, e))?;
    Ok(StudyServer { server, study })
}
