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
    #[error("{path}")]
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
pub struct ServerConfig {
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
    /// Under a study: whether `POST /api/session` (the plain game page) is open to anyone. Off by
    /// default, so a study server serves only the study; when on, plain games get at most a
    /// quarter of `max_games` and never a participant's place.
    pub plain_games_in_study: bool,
    /// Who may read `GET /metrics`: `loopback` (default: a local, unproxied request or the admin
    /// token), `admin` (the admin token only) or `open` (anyone).
    pub metrics: MetricsAccess,
    /// Sources allowed to frame the participant pages (CSP `frame-ancestors`); empty = `'none'`.
    /// The admin pages are never framed.
    pub frame_ancestors: Vec<String>,
}

/// Who may read `GET /metrics` (`server.metrics`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MetricsAccess {
    /// A request from a loopback address that came through no proxy, or one with the admin token.
    #[default]
    Loopback,
    /// Only a request with the admin token (`Authorization: Bearer`).
    Admin,
    /// Anyone.
    Open,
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
    /// Player index the human controls (one person per game; `humans` names several).
    pub human: usize,
    /// Player indices played by people, one session each (empty = just `human`).
    pub humans: Vec<usize>,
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
    /// client that connects and never plays cannot hold a game slot for long.
    pub start_timeout_ms: u64,
    /// A socket that sends nothing (not even a `pong`) for this long is closed.
    pub idle_timeout_ms: u64,
    /// Period of the server's `ping` (round-trip time measurement).
    pub ping_interval_ms: u64,
    /// Largest client message the protocol accepts; larger ones get `too_large` and are dropped.
    pub max_message_bytes: usize,
    /// Largest websocket frame the transport reads at all; larger ones close the socket (code 1009).
    pub max_frame_bytes: usize,
    /// Time a connection has to send a whole HTTP request head; also how long an idle keep-alive
    /// connection (before any websocket upgrade) stays open.
    pub header_read_timeout_ms: u64,
    /// Time from accepting a connection to its first whole request head (a websocket's upgrade
    /// request), however the client spaces its bytes; a connection that has not sent one is closed.
    pub handshake_timeout_ms: u64,
    /// Open connections (websockets included) from one IP address; more are closed at once.
    pub max_connections_per_ip: usize,
    /// Sustained HTTP requests per second from one IP address; more get 429.
    pub requests_per_ip_per_s: u32,
    /// HTTP requests one IP address may make in a burst.
    pub request_burst: u32,
    /// How long a session that never played a game is kept (`POST /api/session` without a game).
    pub session_ttl_ms: u64,
    /// Reverse proxies whose `X-Forwarded-For`/`Forwarded` name the client (addresses or CIDR
    /// ranges, IPv4 or IPv6); empty = the TCP peer is always the client.
    pub trusted_proxies: Vec<String>,
    /// Time a request body has, from its head, to arrive completely; a late one gets 408.
    pub body_timeout_ms: u64,
    /// Least rate, after the first second, at which a request body must arrive (else 408).
    pub body_min_bytes_per_s: u64,
    /// Largest request head (request line and headers) of one connection; larger gets 431.
    pub max_head_bytes: usize,
    /// Bytes all connections together may hold in request heads not yet complete; the connection
    /// whose bytes would pass it is closed.
    pub pending_head_bytes: usize,
    /// Sustained websocket messages a second one socket may send (control frames included).
    pub ws_messages_per_s: u32,
    /// Websocket messages one socket may send in a burst; past the rate it is closed with 1008.
    pub ws_message_burst: u32,
}

/// Most games at once (`server.max_games`).
pub const MAX_GAMES: u64 = 10_000;
/// Longest game in steps (`game.horizon`).
pub const MAX_HORIZON: u64 = 100_000;
/// Longest wait a game keeps a slot for: reconnect grace and start timeout (1 hour).
pub const MAX_WAIT_MS: u64 = 3_600_000;
/// Longest a never-started game keeps its slot (`net.start_timeout_ms`, 10 minutes).
pub const MAX_START_MS: u64 = 600_000;
/// Longest a session that never played is kept (`net.session_ttl_ms`, 5 minutes).
pub const MAX_SESSION_TTL_MS: u64 = 300_000;
/// Largest client message the protocol may accept (`net.max_message_bytes`, 64 KiB).
pub const MAX_MESSAGE_BYTES: u64 = 65_536;
/// Largest websocket frame the transport may read (`net.max_frame_bytes`, 1 MiB).
pub const MAX_FRAME_BYTES: u64 = 1_048_576;

/// The TOML parser's message (line, column, the offending line and the reason) with every line cut
/// to 160 characters: the echoed source line can be a whole hostile file.
fn parse_message(e: &toml::de::Error) -> String {
    let cut = |l: &str| -> String {
        if l.chars().count() > 160 {
            l.chars().take(160).collect::<String>() + "..."
        } else {
            l.to_string()
        }
    };
    let text = e.to_string();
    let lines: Vec<String> = text.trim_end().lines().take(12).map(cut).collect();
    lines.join("\n")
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
            plain_games_in_study: false,
            metrics: MetricsAccess::Loopback,
            frame_ancestors: Vec::new(),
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
            humans: Vec::new(),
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
            start_timeout_ms: 60_000,
            idle_timeout_ms: 20_000,
            ping_interval_ms: 2_000,
            max_message_bytes: 4096,
            max_frame_bytes: 65_536,
            header_read_timeout_ms: 10_000,
            handshake_timeout_ms: 5_000,
            max_connections_per_ip: 256,
            requests_per_ip_per_s: 50,
            request_burst: 200,
            session_ttl_ms: 30_000,
            trusted_proxies: Vec::new(),
            body_timeout_ms: 10_000,
            body_min_bytes_per_s: 500,
            max_head_bytes: 65_536,
            pending_head_bytes: 16 << 20,
            ws_messages_per_s: 60,
            ws_message_burst: 240,
        }
    }
}

impl ServerConfig {
    /// Reads and validates a TOML file.
    pub fn load(path: &Path) -> Result<ServerConfig, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        ServerConfig::parse(&text, path)
    }

    /// Parses and validates TOML text; `path` only names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<ServerConfig, ConfigError> {
        let config: ServerConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: parse_message(&e),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks ranges that the types alone do not: every size and time has an upper bound too, so
    /// a typo cannot turn a limit off (docs/server-config.md lists them).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.game;
        let n = &self.net;
        let within = |field: &str, v: u64, lo: u64, hi: u64| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError::invalid(
                    field,
                    format!("{v} is outside {lo}..={hi}"),
                ))
            }
        };
        within(
            "server.max_games",
            self.server.max_games as u64,
            1,
            MAX_GAMES,
        )?;
        within("game.horizon", u64::from(g.horizon), 1, MAX_HORIZON)?;
        within("game.state_every", u64::from(g.state_every), 1, MAX_HORIZON)?;
        within(
            "net.reconnect_grace_ms",
            n.reconnect_grace_ms,
            0,
            MAX_WAIT_MS,
        )?;
        within("net.start_timeout_ms", n.start_timeout_ms, 1, MAX_START_MS)?;
        within("net.ping_interval_ms", n.ping_interval_ms, 10, 60_000)?;
        within("net.idle_timeout_ms", n.idle_timeout_ms, 20, 600_000)?;
        within(
            "net.max_message_bytes",
            n.max_message_bytes as u64,
            256,
            MAX_MESSAGE_BYTES,
        )?;
        within(
            "net.max_frame_bytes",
            n.max_frame_bytes as u64,
            256,
            MAX_FRAME_BYTES,
        )?;
        within(
            "net.header_read_timeout_ms",
            n.header_read_timeout_ms,
            100,
            120_000,
        )?;
        within(
            "net.max_connections_per_ip",
            n.max_connections_per_ip as u64,
            1,
            100_000,
        )?;
        within(
            "net.requests_per_ip_per_s",
            u64::from(n.requests_per_ip_per_s),
            1,
            100_000,
        )?;
        within(
            "net.request_burst",
            u64::from(n.request_burst),
            1,
            1_000_000,
        )?;
        within(
            "net.handshake_timeout_ms",
            n.handshake_timeout_ms,
            100,
            60_000,
        )?;
        within(
            "net.session_ttl_ms",
            n.session_ttl_ms,
            1_000,
            MAX_SESSION_TTL_MS,
        )?;
        within("net.body_timeout_ms", n.body_timeout_ms, 500, 60_000)?;
        within(
            "net.body_min_bytes_per_s",
            n.body_min_bytes_per_s,
            1,
            100_000_000,
        )?;
        within(
            "net.max_head_bytes",
            n.max_head_bytes as u64,
            8192,
            1_048_576,
        )?;
        within(
            "net.pending_head_bytes",
            n.pending_head_bytes as u64,
            n.max_head_bytes as u64,
            1 << 30,
        )?;
        within(
            "net.ws_messages_per_s",
            u64::from(n.ws_messages_per_s),
            1,
            100_000,
        )?;
        within(
            "net.ws_message_burst",
            u64::from(n.ws_message_burst),
            1,
            1_000_000,
        )?;
        crate::client_addr::TrustedProxies::parse(&n.trusted_proxies)
            .map_err(|e| ConfigError::invalid("net.trusted_proxies", e))?;
        for (i, a) in self.server.frame_ancestors.iter().enumerate() {
            let ok = !a.is_empty()
                && a.len() <= 200
                && a.bytes()
                    .all(|b| b.is_ascii_graphic() && b != b';' && b != b',');
            if !ok {
                return Err(ConfigError::invalid(
                    &format!("server.frame_ancestors[{i}]"),
                    format!("{a:?} is not a CSP source (e.g. \"https://app.example.org\" or \"'self'\")"),
                ));
            }
        }
        if g.layout.trim().is_empty() {
            return Err(ConfigError::invalid("game.layout", "must not be empty"));
        }
        if !(1..=60_000).contains(&g.tick_ms) {
            return Err(ConfigError::invalid(
                "game.tick_ms",
                format!("{} is outside 1..=60000", g.tick_ms),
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

    /// The header-read (and pre-upgrade idle) timeout.
    pub fn header_read_timeout(&self) -> Duration {
        Duration::from_millis(self.header_read_timeout_ms)
    }

    /// The deadline from accept to a connection's first whole request head.
    pub fn handshake_timeout(&self) -> Duration {
        Duration::from_millis(self.handshake_timeout_ms)
    }

    /// The time a request body has to arrive.
    pub fn body_timeout(&self) -> Duration {
        Duration::from_millis(self.body_timeout_ms)
    }

    /// How long an unused session is kept.
    pub fn session_ttl(&self) -> Duration {
        Duration::from_millis(self.session_ttl_ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ServerConfig, ConfigError> {
        ServerConfig::parse(text, Path::new("test.toml"))
    }

    #[test]
    fn a_huge_bad_line_is_not_echoed() {
        let deep = format!("[game]\nlayout = {}\n", "[".repeat(100_000));
        let e = parse(&deep).expect_err("refused").to_string();
        assert!(e.len() < 400, "{} bytes of error: {:.200}", e.len(), e);
        assert!(
            e.contains("test.toml") && e.contains("line 2") && e.contains("layout"),
            "{e}"
        );
    }

    /// Issue 10: a game nobody starts and a session nobody uses hold their place for seconds to a
    /// minute, not the 10 and 15 minutes they used to.
    #[test]
    fn unused_places_expire_within_a_minute_by_default() {
        let n = NetSection::default();
        assert!(n.start_timeout() <= Duration::from_secs(60), "{n:?}");
        assert!(n.session_ttl() <= Duration::from_secs(60), "{n:?}");
        assert!(n.handshake_timeout() < n.header_read_timeout(), "{n:?}");
        // Issue 22: a body has at most 15 s by default, and the proxy list starts empty.
        assert!(n.body_timeout() <= Duration::from_secs(15), "{n:?}");
        assert!(n.trusted_proxies.is_empty());
    }

    #[test]
    fn empty_file_is_the_default() {
        assert_eq!(parse("").unwrap(), ServerConfig::default());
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
            (
                "[net]\nmax_frame_bytes = 9200000000000000000\n",
                "net.max_frame_bytes",
            ),
            (
                "[net]\nmax_message_bytes = 1000000\nmax_frame_bytes = 2000000\n",
                "net.max_message_bytes",
            ),
            ("[net]\nmax_frame_bytes = 2000000\n", "net.max_frame_bytes"),
            (
                "[net]\nstart_timeout_ms = 86400000\n",
                "net.start_timeout_ms",
            ),
            ("[net]\nstart_timeout_ms = 900000\n", "net.start_timeout_ms"),
            ("[net]\nsession_ttl_ms = 900000\n", "net.session_ttl_ms"),
            (
                "[net]\nhandshake_timeout_ms = 50\n",
                "net.handshake_timeout_ms",
            ),
            (
                "[net]\nhandshake_timeout_ms = 600000\n",
                "net.handshake_timeout_ms",
            ),
            (
                "[net]\nreconnect_grace_ms = 86400000\n",
                "net.reconnect_grace_ms",
            ),
            ("[net]\nidle_timeout_ms = 6000000\n", "net.idle_timeout_ms"),
            ("[server]\nmax_games = 10000000\n", "server.max_games"),
            ("[game]\nhorizon = 4000000000\n", "game.horizon"),
            ("[game\n", "test.toml"),
            (
                "[net]\ntrusted_proxies = [\"10.0.0.0/40\"]\n",
                "net.trusted_proxies",
            ),
            ("[net]\nbody_timeout_ms = 600000\n", "net.body_timeout_ms"),
            ("[net]\nmax_head_bytes = 100\n", "net.max_head_bytes"),
            ("[net]\nws_messages_per_s = 0\n", "net.ws_messages_per_s"),
            ("[server]\nmetrics = \"public\"\n", "metrics"),
            (
                "[server]\nframe_ancestors = [\"a; script-src *\"]\n",
                "server.frame_ancestors[0]",
            ),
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
