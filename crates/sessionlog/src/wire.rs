//! Serde adapters for the kitchen's plain types inside log records: joint actions and event sets.
//!
//! The kitchen crate has no serde derives (it stays a plain-data engine), so the record types say how
//! its values are spelled here: an action as the reference spells it (`[dx, dy]` or `"interact"`),
//! an agent's events as a list of the reference's event names.

use kitchen::{Action, Event, EventSet};
use serde::de::{self, Deserializer};
use serde::ser::{SerializeSeq, Serializer};
use serde::Deserialize;

/// `#[serde(with = "wire::joint")]` for a joint action.
pub mod joint {
    use super::*;

    /// Writes one action per agent.
    pub fn serialize<S: Serializer>(joint: &[Action], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(joint.len()))?;
        for a in joint {
            seq.serialize_element(&kitchen::action_to_json(*a))?;
        }
        seq.end()
    }

    /// Reads one action per agent.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Action>, D::Error> {
        let raw = Vec::<serde_json::Value>::deserialize(d)?;
        raw.iter()
            .enumerate()
            .map(|(i, v)| {
                kitchen::action_from_json(v)
                    .map_err(|e| de::Error::custom(format_args!("action of agent {i} ({v}): {e}")))
            })
            .collect()
    }
}

/// `#[serde(with = "wire::events")]` for events by agent.
pub mod events {
    use super::*;

    /// Writes each agent's events as a list of names in the reference's `EVENT_TYPES` order.
    pub fn serialize<S: Serializer>(sets: &[EventSet], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(sets.len()))?;
        for set in sets {
            let names: Vec<&str> = set.iter().map(Event::name).collect();
            seq.serialize_element(&names)?;
        }
        seq.end()
    }

    /// Reads each agent's event names; an unknown name is an error.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<EventSet>, D::Error> {
        let raw = Vec::<Vec<String>>::deserialize(d)?;
        raw.iter()
            .enumerate()
            .map(|(i, names)| {
                let mut set = EventSet::default();
                for n in names {
                    let e = Event::from_name(n).ok_or_else(|| {
                        de::Error::custom(format_args!("agent {i}: unknown event name {n:?}"))
                    })?;
                    set.insert(e);
                }
                Ok(set)
            })
            .collect()
    }
}

/// The event names of one set, for messages.
pub fn event_names(set: EventSet) -> String {
    let names: Vec<&str> = set.iter().map(Event::name).collect();
    serde_json::to_string(&names).unwrap_or_default()
}
