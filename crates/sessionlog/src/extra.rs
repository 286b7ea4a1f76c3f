//! The server's `extra` fields, typed: what a step, a note and the end record of a served game carry
//! beside the replayable facts.
//!
//! The server writes these structs and every reader reads them, so each key is spelled once, here
//! (docs/session-log.md lists them). Every field is optional and unknown keys are ignored when reading,
//! so logs written before a field existed, and logs of other writers (`coach play` writes no `extra`),
//! stay readable. Field order is the order the server always wrote, so the bytes on disk did not change
//! when the map became a struct.

use crate::input::{InputError, KeyRecord, RttRecord};
use crate::record::Map;
use serde::{Deserialize, Serialize};

/// Why the robots had no action ready for a step (`extra.robot`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotMiss {
    /// Their decision for this state had not finished.
    Late,
    /// A robot panicked; the robots stay for the rest of the game.
    Failed,
}

/// A served game's step `extra`: timing, each person's input, and how the robots' decisions went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepExtra {
    /// The server's wall clock when the tick fired (ms since the epoch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_ms: Option<f64>,
    /// How late the tick fired after its schedule (ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_ms: Option<f64>,
    /// The one person's key, in a game of one person (no `player`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key: Option<KeyRecord>,
    /// Each person's key, in a game of several people (each names its `player`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keys: Vec<KeyRecord>,
    /// Each robot's decision time for this step's action (µs, robot order); absent when they were late.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub think_us: Option<Vec<f64>>,
    /// Robots that fell back to STAY this step, with why (`"robot 1: file: why"`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robot_failures: Vec<String>,
    /// Set when the robots had no action ready.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotMiss>,
    /// The one person's round-trip times since the step before (ms), in a game of one person.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtt_ms: Option<Vec<f64>>,
    /// Each person's round-trip times, in a game of several people.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rtts: Vec<RttRecord>,
}

impl StepExtra {
    /// Reads a step record's `extra` (unknown keys are ignored); an error names the field.
    pub fn of(extra: &Map) -> Result<StepExtra, InputError> {
        typed(extra)
    }

    /// Whether nothing is set (the record then has no `extra`).
    pub fn is_empty(&self) -> bool {
        *self == StepExtra::default()
    }

    /// Empties every field, keeping the lists' buffers for the next step.
    pub fn clear(&mut self) {
        self.wall_ms = None;
        self.late_ms = None;
        self.key = None;
        self.keys.clear();
        self.think_us = None;
        self.robot_failures.clear();
        self.robot = None;
        self.rtt_ms = None;
        self.rtts.clear();
    }

    /// The keys applied at this step, by player index; `human` is the header's person for the
    /// one-person form.
    pub fn keys_by_player(&self, human: usize) -> Result<Vec<(usize, KeyRecord)>, InputError> {
        let mut out: Vec<(usize, KeyRecord)> = Vec::new();
        if let Some(k) = &self.key {
            out.push((k.player.unwrap_or(human), k.clone()));
        }
        for k in &self.keys {
            let Some(p) = k.player else {
                return Err(InputError {
                    field: "keys",
                    reason: "an entry has no `player`".into(),
                });
            };
            out.push((p, k.clone()));
        }
        Ok(out)
    }

    /// The round-trip times measured before this step, by player (one-person form: `human`'s).
    pub fn rtts_by_player(&self, human: usize) -> Vec<RttRecord> {
        let mut out = Vec::new();
        if let Some(ms) = &self.rtt_ms {
            out.push(RttRecord {
                player: human,
                ms: ms.clone(),
            });
        }
        out.extend(self.rtts.iter().cloned());
        out
    }
}

/// A served game's note `extra`: whose socket, and when (which fields a kind carries:
/// docs/session-log.md, "note").
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NoteExtra {
    /// The socket a newer one replaced (`replaced`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub old_conn: Option<u64>,
    /// The socket the note is about.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conn: Option<u64>,
    /// The player index whose socket it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub player: Option<usize>,
    /// How long they were away (`reconnect`, ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paused_ms: Option<f64>,
    /// How long the game waits for them (`disconnect`, ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grace_ms: Option<u64>,
    /// The server's wall clock (ms since the epoch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_ms: Option<f64>,
}

impl NoteExtra {
    /// Reads a note's `extra` (unknown keys are ignored); an error names the field.
    pub fn of(extra: &Map) -> Result<NoteExtra, InputError> {
        typed(extra)
    }
}

/// A served game's end `extra`: its id, when it ended, and its tallies.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EndExtra {
    /// The server-made game id (also the log's file name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub game_id: Option<String>,
    /// The server's wall clock at the end (ms since the epoch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_ms: Option<f64>,
    /// Steps at which the robots had no action ready.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_late: Option<u32>,
    /// State frames dropped because a client read too slowly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames_dropped: Option<u32>,
    /// Sockets that dropped during the game.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disconnects: Option<u32>,
    /// Time spent paused (ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paused_ms: Option<f64>,
    /// Player indices whose person stayed away past the grace (reason `disconnect_timeout`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub left: Vec<usize>,
}

impl EndExtra {
    /// Reads an end record's `extra` (unknown keys are ignored); an error names the field.
    pub fn of(extra: &Map) -> Result<EndExtra, InputError> {
        typed(extra)
    }
}

/// Reads one of the typed `extra`s from a record's map, naming the field that does not fit.
fn typed<T: serde::de::DeserializeOwned>(extra: &Map) -> Result<T, InputError> {
    let value = serde_json::Value::Object(extra.clone());
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let field = FIELDS
            .iter()
            .copied()
            .find(|f| {
                path == *f
                    || path.starts_with(&format!("{f}."))
                    || path.starts_with(&format!("{f}["))
            })
            .unwrap_or("extra");
        InputError {
            field,
            reason: e.into_inner().to_string(),
        }
    })
}

/// Every key of the typed `extra`s, for naming the field of an error.
const FIELDS: &[&str] = &[
    "wall_ms",
    "late_ms",
    "key",
    "keys",
    "think_us",
    "robot_failures",
    "robot",
    "rtt_ms",
    "rtts",
    "old_conn",
    "conn",
    "player",
    "paused_ms",
    "grace_ms",
    "game_id",
    "robot_late",
    "frames_dropped",
    "disconnects",
    "left",
];
