//! [`EndReason`]: why a game stopped, one closed list shared by the log, the server, the study and the
//! browser client (`web/play.js` names every variant; a server test checks it).
//!
//! It lives here because the end record is where a reason is kept for good; the server's `end` message
//! and the study's outcome read the same type, so a new reason cannot reach one of them unnamed.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Why a game ended, spelled in snake_case on the wire and in logs.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Every step of the horizon was played.
    Horizon,
    /// The player's connection stayed away longer than the reconnect grace.
    DisconnectTimeout,
    /// The player never sent `start` in time.
    StartTimeout,
    /// The server shut down.
    Shutdown,
    /// Writing the session log failed, so the game stopped.
    LogError,
    /// The game task died without writing an end (a bug); never in a log.
    Aborted,
    /// Only on the wire: the session has no game (left) to play.
    NoGame,
    /// Only on the wire, to a person who stayed: their partner's connection stayed away longer than
    /// the grace (the log's end record says `disconnect_timeout` and names the seat in `left`).
    PartnerLeft,
}

impl EndReason {
    /// Every reason, in declaration order.
    pub const ALL: [EndReason; 8] = [
        EndReason::Horizon,
        EndReason::DisconnectTimeout,
        EndReason::StartTimeout,
        EndReason::Shutdown,
        EndReason::LogError,
        EndReason::Aborted,
        EndReason::NoGame,
        EndReason::PartnerLeft,
    ];

    /// The wire spelling, e.g. `"start_timeout"`.
    pub fn as_str(self) -> &'static str {
        match self {
            EndReason::Horizon => "horizon",
            EndReason::DisconnectTimeout => "disconnect_timeout",
            EndReason::StartTimeout => "start_timeout",
            EndReason::Shutdown => "shutdown",
            EndReason::LogError => "log_error",
            EndReason::Aborted => "aborted",
            EndReason::NoGame => "no_game",
            EndReason::PartnerLeft => "partner_left",
        }
    }
}

impl fmt::Display for EndReason {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spelling_matches_serde() {
        for r in EndReason::ALL {
            let json = serde_json::to_string(&r).unwrap();
            assert_eq!(json, format!("\"{}\"", r.as_str()));
            assert_eq!(serde_json::from_str::<EndReason>(&json).unwrap(), r);
        }
        assert!(serde_json::from_str::<EndReason>("\"bored\"").is_err());
    }
}
