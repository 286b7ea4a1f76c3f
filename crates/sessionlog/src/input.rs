//! What the server records of each person's input in a step's `extra`: the key it applied and the
//! round-trip times it measured, per seat.
//!
//! A game with one person writes `extra.key` (one [`KeyRecord`], no `player`) and `extra.rtt_ms` (a
//! list of milliseconds), as every log before games of several people did. A game of several people
//! writes `extra.keys` (a list of [`KeyRecord`]s, each naming its `player`) and `extra.rtts` (a list of
//! [`RttRecord`]s). [`keys_of`] and [`rtts_of`] read both forms, so old logs stay readable; the keys
//! themselves are spelled once, in [`crate::extra::StepExtra`].

use crate::extra::StepExtra;
use crate::record::Map;
use serde::{Deserialize, Serialize};

/// One person's key as the game applied it at a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyRecord {
    /// The player index (only in games of several people).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub player: Option<usize>,
    /// The client's sequence number of the key.
    pub seq: u64,
    /// The client's clock when it sent the key (ms).
    pub client_time: f64,
    /// The server's wall clock when the key arrived (ms).
    pub recv_ms: f64,
    /// The connection the key came on.
    pub conn: u64,
    /// Keys of this person overwritten before this step applied one.
    pub superseded: u32,
}

/// One person's round-trip times measured since the step before.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RttRecord {
    /// The player index.
    pub player: usize,
    /// Round-trip times (ms).
    pub ms: Vec<f64>,
}

/// Why a record's typed `extra` could not be read.
#[derive(Debug, thiserror::Error)]
#[error("extra `{field}`: {reason}")]
pub struct InputError {
    /// The field (`key`, `keys`, `rtt_ms`, `rtts`, ...).
    pub field: &'static str,
    /// What was wrong.
    pub reason: String,
}

/// The keys applied at a step, by player index; `human` is the header's person for the one-person form
/// (through [`StepExtra`], the one spelling of the step's `extra`).
pub fn keys_of(extra: &Map, human: usize) -> Result<Vec<(usize, KeyRecord)>, InputError> {
    StepExtra::of(extra)?.keys_by_player(human)
}

/// The round-trip times measured before a step, by player index (one-person form: `human`'s).
pub fn rtts_of(extra: &Map, human: usize) -> Result<Vec<RttRecord>, InputError> {
    Ok(StepExtra::of(extra)?.rtts_by_player(human))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn map(v: serde_json::Value) -> Map {
        v.as_object().cloned().unwrap_or_default()
    }

    #[test]
    fn reads_the_one_person_form() {
        let e = map(
            json!({"key": {"seq": 3, "client_time": 1.5, "recv_ms": 2.0, "conn": 7,
                                   "superseded": 0}, "rtt_ms": [31.5]}),
        );
        let keys = keys_of(&e, 1).unwrap();
        assert_eq!(keys.len(), 1);
        assert_eq!((keys[0].0, keys[0].1.seq), (1, 3));
        assert_eq!(
            rtts_of(&e, 1).unwrap()[0],
            RttRecord {
                player: 1,
                ms: vec![31.5]
            }
        );
    }

    #[test]
    fn reads_the_several_people_form() {
        let e = map(json!({"keys": [
            {"player": 0, "seq": 3, "client_time": 1.5, "recv_ms": 2.0, "conn": 7, "superseded": 1},
            {"player": 1, "seq": 9, "client_time": 4.0, "recv_ms": 2.5, "conn": 8, "superseded": 0}],
            "rtts": [{"player": 1, "ms": [12.0, 14.0]}]}));
        let keys = keys_of(&e, 0).unwrap();
        assert_eq!(
            keys.iter().map(|k| (k.0, k.1.seq)).collect::<Vec<_>>(),
            [(0, 3), (1, 9)]
        );
        assert_eq!(rtts_of(&e, 0).unwrap()[0].player, 1);
    }

    #[test]
    fn names_the_bad_field() {
        let e = map(
            json!({"keys": [{"seq": 3, "client_time": 1.5, "recv_ms": 2.0, "conn": 7,
                                     "superseded": 0}]}),
        );
        assert!(keys_of(&e, 0).unwrap_err().to_string().contains("`keys`"));
        let e = map(json!({"rtt_ms": "fast"}));
        assert!(rtts_of(&e, 0).unwrap_err().to_string().contains("`rtt_ms`"));
    }
}
