//! The server's configuration: a TOML file (docs/server-config.md), its defaults, and its validation.
//!
//! Every field has a default, so an empty file (or no file) is a working server. Unknown fields are
//! rejected rather than ignored, because a misspelt `tick_ms` silently falling back to the default would
//! run a whole study at the wrong speed. Checks that need the layouts or the bots (does the layout exist,
//! does the robot agent build) happen in [`crate::spec`], when the config becomes a [`crate::GameSpec`].

use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A configuration problem, naming the field (`game.tick_ms`) or file and the reason.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The config file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML or has a field of the wrong type or name.
    #[error("{path}: {message}")]
    Parse {
        /// The config file (or `<text>`).
        path: PathBuf,
        /// The TOML parser's message, which names the field, line and column.
        message: String,
    },
    /// A field has a value outside its allowed range.
    #[error("{field}: {reason}")]
    Invalid {
        /// Dotted field name, e.g. `game.tick_ms`.
        field: String,
        /// Why the value is rejected.
        reason: String,
    },
}

impl ConfigError {
    /// A rejected value of `field`.
    pub fn invalid(field: &str, reason: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            field: field.to_string(),
            reason: reason.into(),
        }
    }
}

/// The whole configuration file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Where to listen, where data goes, what to serve.
    pub server: ServerSection,
    /// The game every new session plays (until a study flow decides otherwise).
    pub game: GameSection,
    /// Websocket limits and timers.
    pub net: NetSection,
}

/// `[server]`: addresses and directories.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServerSection {
    /// Listening address, `host:port`.
    pub addr: SocketAddr,
    /// Data directory; game logs go to `<data>/games/<game_id>.jsonl`.
    pub data: PathBuf,
    /// Directory of the browser client; `None` = `./web` if it exists, else the copy embedded at build.
    pub web: Option<PathBuf>,
    /// Extra directories searched for `.layout` files before the built-in layouts.
    pub layout_dirs: Vec<PathBuf>,
    /// Most games running at once; further sessions are refused with `server_full`.
    pub max_games: usize,
}

/// `[game]`: the default game.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GameSection {
    /// Layout name (built-in or in `layout_dirs`) or path to a `.layout` file.
    pub layout: String,
    /// Game length in steps.
    pub horizon: u32,
    /// Tick period in milliseconds: one step per tick.
    pub tick_ms: u64,
    /// Player index the human controls.
    pub human: usize,
    /// Agent names (as `bots::build` knows them) for the other player indices, in index order.
    pub robots: Vec<String>,
    /// Seed of the robots' random choices; `None` draws a fresh seed per game (always logged).
    pub seed: Option<u64>,
    /// Steps between full states in the log (1 = every step carries its state).
    pub state_every: u32,
}

/// `[net]`: websocket limits and timers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetSection {
    /// How long a game waits, paused, for a dropped player to reconnect before it ends.
    pub reconnect_grace_ms: u64,
    /// How long a game waits for its player's `start` before it ends (reason `start_timeout`), so a
    /// client that connects and never plays cannot hold a game slot.
    pub start_timeout_ms: u64,
    /// A socket that sends nothing (not even a `pong`) for this long is closed.
    pub idle_timeout_ms: u64,
    /// Period of the server's `ping` (round-trip time measurement).
    pub ping_interval_ms: u64,
    /// Largest client message the protocol accepts; larger ones get `too_large` and are dropped.
    pub max_message_bytes: usize,
    /// Largest websocket frame the transport reads at all; larger ones close the socket (code 1009).
    pub max_frame_bytes: usize,
}

/// The layout the built-in default plays.
pub const DEFAULT_LAYOUT: &str = "teaching_kitchen";
/// The layout used when [`DEFAULT_LAYOUT`] is not available in this build.
pub const FALLBACK_LAYOUT: &str = "cramped_room";

impl Default for ServerSection {
    fn default() -> ServerSection {
        ServerSection {
            addr: SocketAddr::from(([127, 0, 0, 1], 8080)),
            data: PathBuf::from("data"),
            web: None,
            layout_dirs: Vec::new(),
            max_games: 1000,
        }
    }
}

impl Default for GameSection {
    fn default() -> GameSection {
        GameSection {
            layout: DEFAULT_LAYOUT.to_string(),
            horizon: 400,
            tick_ms: 150,
            human: 0,
            robots: vec!["expert".to_string()],
            seed: None,
            state_every: 1,
        }
    }
}

impl Default for NetSection {
    fn default() -> NetSection {
        NetSection {
            reconnect_grace_ms: 30_000,
            start_timeout_ms: 600_000,
            idle_timeout_ms: 20_000,
            ping_interval_ms: 2_000,
            max_message_bytes: 4096,
            max_frame_bytes: 65_536,
        }
    }
}

impl Config {
    /// Reads and validates a TOML file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Config::parse(&text, path)
    }

    /// Parses and validates TOML text; `path` only names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Config, ConfigError> {
        let config: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks ranges that the types alone do not.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.game;
        let n = &self.net;
        if g.layout.trim().is_empty() {
            return Err(ConfigError::invalid("game.layout", "must not be empty"));
        }
        if g.horizon == 0 {
            return Err(ConfigError::invalid(
                "game.horizon",
                "must be at least 1 step",
            ));
        }
        if !(1..=60_000).contains(&g.tick_ms) {
            return Err(ConfigError::invalid(
                "game.tick_ms",
                format!("{} is outside 1..=60000", g.tick_ms),
            ));
        }
        if g.state_every == 0 {
            return Err(ConfigError::invalid(
                "game.state_every",
                "must be at least 1",
            ));
        }
        if self.server.max_games == 0 {
            return Err(ConfigError::invalid(
                "server.max_games",
                "must be at least 1",
            ));
        }
        if n.start_timeout_ms == 0 {
            return Err(ConfigError::invalid(
                "net.start_timeout_ms",
                "must be positive",
            ));
        }
        if n.ping_interval_ms == 0 {
            return Err(ConfigError::invalid(
                "net.ping_interval_ms",
                "must be positive",
            ));
        }
        if n.idle_timeout_ms <= n.ping_interval_ms {
            return Err(ConfigError::invalid(
                "net.idle_timeout_ms",
                format!(
                    "{} must exceed net.ping_interval_ms ({}), or every answered socket would time out",
                    n.idle_timeout_ms, n.ping_interval_ms
                ),
            ));
        }
        if n.max_message_bytes < 256 {
            return Err(ConfigError::invalid(
                "net.max_message_bytes",
                "must be at least 256",
            ));
        }
        if n.max_frame_bytes < n.max_message_bytes {
            return Err(ConfigError::invalid(
                "net.max_frame_bytes",
                format!(
                    "must be at least net.max_message_bytes ({})",
                    n.max_message_bytes
                ),
            ));
        }
        Ok(())
    }

    /// The tick period.
    pub fn tick(&self) -> Duration {
        Duration::from_millis(self.game.tick_ms)
    }
}

impl NetSection {
    /// The reconnect grace period.
    pub fn grace(&self) -> Duration {
        Duration::from_millis(self.reconnect_grace_ms)
    }

    /// How long a game waits for `start`.
    pub fn start_timeout(&self) -> Duration {
        Duration::from_millis(self.start_timeout_ms)
    }

    /// The idle timeout.
    pub fn idle_timeout(&self) -> Duration {
        Duration::from_millis(self.idle_timeout_ms)
    }

    /// The server ping period.
    pub fn ping_interval(&self) -> Duration {
        Duration::from_millis(self.ping_interval_ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Config, ConfigError> {
        Config::parse(text, Path::new("test.toml"))
    }

    #[test]
    fn empty_file_is_the_default() {
        assert_eq!(parse("").unwrap(), Config::default());
    }

    #[test]
    fn fields_override_defaults() {
        let c = parse("[game]\ntick_ms = 10\nhorizon = 20\n[server]\naddr = \"0.0.0.0:9000\"\n")
            .unwrap();
        assert_eq!(c.game.tick_ms, 10);
        assert_eq!(c.game.horizon, 20);
        assert_eq!(c.server.addr.port(), 9000);
        assert_eq!(c.net, NetSection::default());
    }

    #[test]
    fn bad_files_name_the_field_and_reason() {
        let cases = [
            ("[game]\ntick_msec = 10\n", "tick_msec"),
            ("[game]\ntick_ms = \"fast\"\n", "tick_ms"),
            ("[game]\ntick_ms = 0\n", "game.tick_ms"),
            ("[game]\nhorizon = 0\n", "game.horizon"),
            ("[server]\naddr = \"localhost\"\n", "addr"),
            (
                "[net]\nidle_timeout_ms = 100\nping_interval_ms = 200\n",
                "net.idle_timeout_ms",
            ),
            (
                "[net]\nmax_frame_bytes = 300\nmax_message_bytes = 4096\n",
                "net.max_frame_bytes",
            ),
            ("[nett]\n", "nett"),
            ("[game\n", "test.toml"),
        ];
        for (text, needle) in cases {
            let e = parse(text).expect_err(text).to_string();
            assert!(
                e.contains(needle),
                "{text:?}: error {e:?} does not name {needle:?}"
            );
        }
    }
}
