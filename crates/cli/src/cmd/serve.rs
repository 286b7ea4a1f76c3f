//! `coach serve`: the study server (crate `server`) with a config file and command-line overrides.
//!
//! With no arguments it serves the built-in default on 127.0.0.1:8080 with data under ./data. SIGTERM
//! and Ctrl-C end every game with reason `shutdown` and wait for the end records before exiting.

use anyhow::Context;
use server::{ServerConfig, WebRoot};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

/// Command-line options of `coach serve`.
#[derive(clap::Args)]
pub struct Args {
    /// TOML configuration file (docs/server-config.md); without it, the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Listening address (overrides `server.addr`).
    #[arg(long)]
    addr: Option<SocketAddr>,
    /// Data directory (overrides `server.data`); logs go to DATA/games/.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Directory of the browser client (overrides `server.web`).
    #[arg(long)]
    web: Option<PathBuf>,
    /// Study file (docs/study-config.md); without it the embedded default study is served.
    #[arg(long, conflicts_with = "game_only")]
    study: Option<PathBuf>,
    /// Serve only the plain single game of `[game]` (no study, no landing page).
    #[arg(long)]
    game_only: bool,
}

/// Runs the server until SIGTERM or Ctrl-C.
pub fn run(args: Args) -> anyhow::Result<()> {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .try_init();
    let mut config = match &args.config {
        Some(path) => ServerConfig::load(path)?,
        None => ServerConfig::default(),
    };
    if let Some(a) = args.addr {
        config.server.addr = a;
    }
    if let Some(d) = args.data {
        config.server.data = d;
    }
    if let Some(w) = args.web {
        config.server.web = Some(w);
    }
    config.validate()?;
    if !args.game_only {
        return super::study::serve(config, args.study.as_deref());
    }
    runtime()?.block_on(async move {
        let data = config.server.data.clone();
        let web = web_label(&config)?;
        let server = server::start_default(config).await?;
        eprintln!(
            "coach serve: http://{} (logs in {}, client from {web}); Ctrl-C to stop",
            server.addr,
            data.join("games").display()
        );
        shutdown_on_signal(Arc::clone(&server.app));
        server.wait().await.context("serving")?;
        eprintln!("coach serve: stopped");
        anyhow::Ok(())
    })
}

/// The multi-threaded tokio runtime the serving subcommands run on.
pub(crate) fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// Where the browser client is served from, for the start-up line (fails like the server would).
pub(crate) fn web_label(config: &ServerConfig) -> anyhow::Result<String> {
    Ok(match WebRoot::resolve(config)? {
        WebRoot::Dir(d) => d.display().to_string(),
        WebRoot::Embedded => "embedded copy".to_string(),
    })
}

/// Spawns the task that shuts `app` down (ending every game with its log) on Ctrl-C or SIGTERM.
pub(crate) fn shutdown_on_signal(app: Arc<server::App>) {
    tokio::spawn(async move {
        stop_signal().await;
        eprintln!("coach serve: shutting down, finishing every game's log");
        app.shutdown();
    });
}

/// Resolves on Ctrl-C or (on Unix) SIGTERM.
async fn stop_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = term => {}
    }
}
