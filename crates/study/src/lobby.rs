//! The waiting room: participants of a condition whose games need several people wait here until
//! there are enough of them, and get the condition's fallback when nobody comes in time.
//!
//! It is pure: no clock and no I/O. The caller passes the time of every call and logs the
//! [`LobbyEvent`]s each call returns (every wait, group, leave and fallback is one), and calls
//! [`Lobby::expire`] at [`Lobby::next_deadline`] so fallbacks fire on time. The rules:
//! - one queue per condition, in arrival order; a group is the first `size` people of one queue, so
//!   groups never cross conditions and nobody is passed over;
//! - a participant still waiting `wait_ms` after arriving gets the fallback at exactly that time
//!   (the event carries the deadline, not the time of the call that noticed it); a deadline that
//!   falls on an arrival's time fires before the arrival is placed;
//! - leaving takes the participant out of the queue; rejoining is a new arrival (the back of the
//!   queue, a new wait). A `retry` fallback leaves them out too, to rejoin when they choose.

use crate::pairing::{Fallback, Pairing};
use crate::participant::ParticipantId;
use crate::record::Millis;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// One condition's rules in the room.
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    /// People per game (2 or more).
    pub size: usize,
    /// How long a participant waits before the fallback.
    pub wait_ms: Millis,
    /// What they get then.
    pub fallback: Fallback,
}

impl Room {
    /// The room for a condition's pairing, or `None` when its games need only one person.
    pub fn for_pairing(p: &Pairing) -> Option<Room> {
        (p.group_size() >= 2).then(|| Room {
            size: p.group_size(),
            wait_ms: p.wait_ms(),
            fallback: p.fallback.clone(),
        })
    }
}

/// Something that happened in the room, for the caller to log and act on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LobbyEvent {
    /// A participant started waiting.
    Waiting {
        /// Who.
        participant: ParticipantId,
        /// Their condition.
        condition: String,
        /// When they arrived.
        at: Millis,
    },
    /// A group formed: these people play one game, in seat order (arrival order).
    Grouped {
        /// The condition.
        condition: String,
        /// The members, first arrival first.
        members: Vec<ParticipantId>,
        /// How long each member waited, in member order.
        waited_ms: Vec<Millis>,
        /// When the group formed.
        at: Millis,
    },
    /// A participant left before a group formed.
    Left {
        /// Who.
        participant: ParticipantId,
        /// Their condition.
        condition: String,
        /// How long they had waited.
        waited_ms: Millis,
        /// When they left.
        at: Millis,
    },
    /// Nobody came in time: the participant gets the condition's fallback.
    Fallback {
        /// Who.
        participant: ParticipantId,
        /// Their condition.
        condition: String,
        /// What they get.
        fallback: Fallback,
        /// How long they waited (the room's `wait_ms`).
        waited_ms: Millis,
        /// The deadline: arrival plus `wait_ms`.
        at: Millis,
    },
}

impl LobbyEvent {
    /// The participants the event is about (a group names all its members).
    pub fn participants(&self) -> Vec<&ParticipantId> {
        match self {
            LobbyEvent::Waiting { participant, .. }
            | LobbyEvent::Left { participant, .. }
            | LobbyEvent::Fallback { participant, .. } => vec![participant],
            LobbyEvent::Grouped { members, .. } => members.iter().collect(),
        }
    }
}

/// The room where condition `condition`'s in-turn groups form (at the first training round): apart
/// from its evaluation room, so people who train together are never grouped with people who
/// wait for an evaluation game.
pub fn training_room(condition: &str) -> String {
    format!("{condition}/training")
}

/// The file in a participant's directory that keeps their [`LobbyEvent`]s, one JSON line each.
pub const LOBBY_LOG: &str = "lobby.jsonl";

/// The events of a `lobby.jsonl` text, oldest first; a line cut off by a crash is skipped.
pub fn read_events(text: &str) -> Vec<LobbyEvent> {
    text.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// A call the room cannot honour.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LobbyError {
    /// The condition has no room (unknown, or its games need one person).
    #[error("condition {0:?} has no waiting room")]
    NoRoom(String),
    /// The participant is already waiting.
    #[error("participant {participant} is already waiting in condition {condition:?}")]
    AlreadyWaiting {
        /// Who.
        participant: ParticipantId,
        /// Where.
        condition: String,
    },
    /// The participant is not waiting.
    #[error("participant {0} is not waiting")]
    NotWaiting(ParticipantId),
    /// Time went backwards between calls.
    #[error("time {now} ms is before the room's last call at {last} ms")]
    TimeWentBack {
        /// The time given.
        now: Millis,
        /// The latest time seen.
        last: Millis,
    },
}

/// Where a waiting participant is, for the page's "waiting for a partner" view.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Wait {
    /// Their condition.
    pub condition: String,
    /// When they arrived.
    pub since: Millis,
    /// How many people the group still needs besides them.
    pub missing: usize,
}

#[derive(Clone, Debug)]
struct Waiter {
    id: ParticipantId,
    since: Millis,
}

/// The waiting room of every condition that groups people.
#[derive(Clone, Debug, Default)]
pub struct Lobby {
    rooms: HashMap<String, (Room, Vec<Waiter>)>,
    last: Millis,
}

impl Lobby {
    /// A room per named condition.
    pub fn new(rooms: impl IntoIterator<Item = (String, Room)>) -> Lobby {
        Lobby {
            rooms: rooms
                .into_iter()
                .map(|(name, room)| (name, (room, Vec::new())))
                .collect(),
            last: 0,
        }
    }

    /// The rooms of a study: one per condition whose pairing seats two or more people, named as
    /// the condition, and a second one ([`training_room`]) where an in-turn condition's groups form
    /// at the first training round.
    pub fn for_study(c: &crate::StudyConfig) -> Lobby {
        Lobby::new(c.conditions.iter().flat_map(|cond| {
            let p = cond.pairing.as_ref();
            let room = p.and_then(Room::for_pairing);
            let training = room
                .clone()
                .filter(|_| p.is_some_and(|p| p.in_turn()))
                .map(|r| (training_room(&cond.name), r));
            room.map(|r| (cond.name.clone(), r))
                .into_iter()
                .chain(training)
        }))
    }

    fn clock(&mut self, now: Millis) -> Result<Vec<LobbyEvent>, LobbyError> {
        if now < self.last {
            return Err(LobbyError::TimeWentBack {
                now,
                last: self.last,
            });
        }
        self.last = now;
        Ok(self.expire_due(now))
    }

    /// `participant` of `condition` arrives at `now`: they wait, or complete a group. Fallbacks due
    /// by `now` fire first.
    pub fn join(
        &mut self,
        participant: ParticipantId,
        condition: &str,
        now: Millis,
    ) -> Result<Vec<LobbyEvent>, LobbyError> {
        if !self.rooms.contains_key(condition) {
            return Err(LobbyError::NoRoom(condition.to_string()));
        }
        // Checked before anything changes, so an error loses no event; a wait that runs out by
        // `now` is over, and the participant may join again.
        let still = |w: &Wait| w.since.saturating_add(self.rooms[&w.condition].0.wait_ms) > now;
        if let Some(w) = self.wait(&participant).filter(still) {
            return Err(LobbyError::AlreadyWaiting {
                participant,
                condition: w.condition,
            });
        }
        let mut events = self.clock(now)?;
        let (room, queue) = self
            .rooms
            .get_mut(condition)
            .ok_or_else(|| LobbyError::NoRoom(condition.to_string()))?;
        events.push(LobbyEvent::Waiting {
            participant: participant.clone(),
            condition: condition.to_string(),
            at: now,
        });
        queue.push(Waiter {
            id: participant,
            since: now,
        });
        if queue.len() >= room.size {
            let group: Vec<Waiter> = queue.drain(..room.size).collect();
            events.push(LobbyEvent::Grouped {
                condition: condition.to_string(),
                waited_ms: group.iter().map(|w| now - w.since).collect(),
                members: group.into_iter().map(|w| w.id).collect(),
                at: now,
            });
        }
        Ok(events)
    }

    /// `participant` leaves the room at `now` (closed the page, or chose to stop waiting). If their
    /// wait ran out by `now`, the answer is their fallback, not a leave.
    pub fn leave(
        &mut self,
        participant: &ParticipantId,
        now: Millis,
    ) -> Result<Vec<LobbyEvent>, LobbyError> {
        if self.wait(participant).is_none() {
            return Err(LobbyError::NotWaiting(participant.clone()));
        }
        let mut events = self.clock(now)?;
        let found = self.rooms.iter_mut().find_map(|(name, (_, q))| {
            let i = q.iter().position(|w| &w.id == participant)?;
            Some((name.clone(), q.remove(i)))
        });
        if let Some((condition, w)) = found {
            events.push(LobbyEvent::Left {
                participant: w.id,
                condition,
                waited_ms: now - w.since,
                at: now,
            });
        }
        Ok(events)
    }

    /// Fires every fallback due by `now`, in deadline order.
    pub fn expire(&mut self, now: Millis) -> Result<Vec<LobbyEvent>, LobbyError> {
        self.clock(now)
    }

    fn expire_due(&mut self, now: Millis) -> Vec<LobbyEvent> {
        let mut due: Vec<LobbyEvent> = Vec::new();
        for (name, (room, queue)) in &mut self.rooms {
            let wait = room.wait_ms;
            queue.retain(|w| {
                let deadline = w.since.saturating_add(wait);
                if deadline > now {
                    return true;
                }
                due.push(LobbyEvent::Fallback {
                    participant: w.id.clone(),
                    condition: name.clone(),
                    fallback: room.fallback.clone(),
                    waited_ms: wait,
                    at: deadline,
                });
                false
            });
        }
        due.sort_by_key(event_key);
        due
    }

    /// The earliest time a fallback falls due, if anyone is waiting.
    pub fn next_deadline(&self) -> Option<Millis> {
        self.rooms
            .values()
            .flat_map(|(room, q)| q.iter().map(|w| w.since.saturating_add(room.wait_ms)))
            .min()
    }

    /// Where `participant` is waiting, if they are.
    pub fn wait(&self, participant: &ParticipantId) -> Option<Wait> {
        self.rooms.iter().find_map(|(name, (room, q))| {
            let w = q.iter().find(|w| &w.id == participant)?;
            Some(Wait {
                condition: name.clone(),
                since: w.since,
                missing: room.size - q.len(),
            })
        })
    }
}

/// Fallbacks sort by deadline, then condition and participant, so the order never depends on the
/// hash map's.
fn event_key(e: &LobbyEvent) -> (Millis, String, String) {
    match e {
        LobbyEvent::Fallback {
            at,
            condition,
            participant,
            ..
        } => (*at, condition.clone(), participant.to_string()),
        _ => (0, String::new(), String::new()),
    }
}
