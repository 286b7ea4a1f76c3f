//! The coach study server: games played by a human in the browser with robot partners, over websockets.
//!
//! The server is authoritative: each game is a tokio task that ticks at a fixed period and advances the
//! kitchen exactly one step per tick; a game is `horizon` steps long, never a wall-clock duration. The
//! client only sends keys and draws the states it is sent. Every game writes a session log
//! (crate `sessionlog`) that `coach replay` verifies.
//!
//! Layout:
//! - [`config`]: the TOML configuration, defaults and validation (docs/server-config.md).
//! - [`spec`]: [`GameSpec`], the definition of one game; the seam for a study flow.
//! - [`game`]: [`spawn_game`] and the game task, in files by concept: handle, key mailbox, people
//!   (pause/resume), the biased loop, the tick, the frames.
//! - [`robot`]: the robots' thinking, off the tick path.
//! - [`logfile`]: the game's log file; [`log_writer`]: the thread that writes every game's lines
//!   off the tick (kill -9 loses at most the last tick).
//! - [`registry`]: sessions (tokens) and which game each plays ([`GameSource`]).
//! - [`ws`]: one websocket connection; [`protocol`]: the typed wire messages (docs/protocol.md);
//!   [`outbox`]: a connection's send queue.
//! - [`app`]: routes, static files, start and graceful stop; [`metrics`]: counters and `/metrics`.
//! - [`serve`]: the accept loop and its limits (header-read timeout, per-IP connections and
//!   request rate, open-file limit; silent sockets give way to clients that speak);
//!   [`client_addr`]: who the client is behind a trusted proxy ([`ClientAddr`], the request
//!   extension every per-address limit reads); [`limiter`]: the one bounded per-address rate
//!   limiter; [`slow_body`]: request bodies with a deadline; [`head_budget`]: the bytes held in
//!   unfinished request heads; [`security_headers`]: the CSP and friends on every response.
//! - The clients that test and load it (a small client, hostile traffic, `coach loadtest`'s engine)
//!   are not here: they are the `loadkit` crate, which reaches this server only over the network.
//! - [`study_web`]: the participant journey, its pages and the admin pages (docs/study-config.md).
//!
//! **Architecture invariant:** only this crate knows HTTP and websockets; the game loop never waits on
//! a client, a robot or a lock held by a client (keys go through a one-slot mailbox, frames through a
//! queue that, when full, drops the oldest queued state and never a control frame, robots answer through a oneshot that is only polled).

pub mod app;
pub mod client_addr;
pub mod config;
pub mod game;
pub mod head_budget;
pub mod limiter;
pub mod log_writer;
pub mod logfile;
pub mod metrics;
pub mod outbox;
pub mod protocol;
pub mod registry;
pub mod robot;
pub mod security_headers;
pub mod serve;
pub mod slow_body;
pub mod spec;
pub mod study_web;
pub mod ws;

pub use app::{router, start, start_default, App, RunningServer, StartError, WebRoot};
pub use client_addr::ClientAddr;
pub use config::{ConfigError, ServerConfig};
pub use game::{spawn_game, Ending, GameEnv, GameHandle, SpawnError, Status};
pub use registry::{GameSource, OneGame, Registry, RegistryError, Session};
pub use spec::{GameSpec, Meta, SpecError};
