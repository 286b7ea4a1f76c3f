//! The waiting room on the server: participants whose evaluation game needs several people (their
//! condition's `pairing` seats two or more `"human"`s) wait here for a group.
//!
//! The rules are the pure [`study::lobby::Lobby`]'s; this module supplies its clock, a timer task
//! that calls [`Lobby::expire`] at [`Lobby::next_deadline`] so fallbacks fire on time, the page's
//! view ([`WaitView`], polled through `GET /study/api/wait`), and what each event means for the
//! participant's next game ([`Place`]). Every event is written to the participants' `lobby.jsonl`
//! through the service. A group's game is spawned once, by the first member who asks to play, and
//! every member plays their own seat of it (`games`).

use super::flow::{now, Study, StudyError};
use crate::game::GameHandle;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard, Weak};
use study::lobby::{Lobby, LobbyEvent};
use study::pairing::{Fallback, Occupant, Pairing};
use study::record::GroupRecord;
use study::{Millis, ParticipantId, Slot};
use tokio::sync::{Mutex as AsyncMutex, Notify};

/// A group that formed in the room and the game it plays.
pub(crate) struct Group {
    /// The members in seat order (arrival order).
    pub(crate) members: Vec<ParticipantId>,
    /// The group's game, once a member asked to play: its handle and every member's token.
    pub(crate) game: AsyncMutex<Option<(GameHandle, Vec<String>)>>,
}

/// A group that trains in turn (`pairing.training = "in-turn"`), on the server: formed once in the
/// room (its members and seats are in every member's record, so a restart rebuilds it), it plays
/// one shared game per round, by the round's log name (the same in every member's directory: the
/// group's rounds and attempts stay in step); a round's entry goes once it ended.
#[derive(Default)]
pub(crate) struct Team {
    pub(crate) games: AsyncMutex<HashMap<String, TeamGame>>,
}

/// One shared game of a team.
#[derive(Clone)]
pub(crate) struct TeamGame {
    pub(crate) handle: GameHandle,
    /// Every member's token, in member order.
    pub(crate) tokens: Vec<String>,
    /// The member taught in it (a training round).
    pub(crate) student: Option<Taught>,
}

/// The student of a shared training round: whose end is recorded first, so the partners' rounds
/// follow theirs.
#[derive(Clone, Debug)]
pub(crate) struct Taught {
    pub(crate) id: ParticipantId,
    /// Their player index.
    pub(crate) seat: usize,
    /// The round's log name in their directory.
    pub(crate) log: String,
}

/// Where a participant stands in the room.
#[derive(Clone)]
pub(crate) enum Place {
    /// Waiting since `since`.
    Waiting { since: Millis },
    /// In a group, as member `index`.
    Grouped { group: Arc<Group>, index: usize },
    /// Nobody came in time.
    Fallback { fallback: Fallback },
    /// They left the room.
    Left,
}

/// The room's state on the server.
pub(crate) struct Room {
    lobby: Mutex<Lobby>,
    places: Mutex<HashMap<ParticipantId, Place>>,
    /// The in-turn groups, by their members.
    teams: Mutex<HashMap<Vec<ParticipantId>, Arc<Team>>>,
    /// Wakes the timer when a deadline may have moved.
    wake: Notify,
    /// Each participant's joins and leaves ([`MOVES_PER_MINUTE`]).
    moves: crate::limiter::Limiter<ParticipantId>,
}

/// Joins and leaves of the waiting room one participant may make per minute (a burst of as many):
/// each is a line in their `lobby.jsonl`, so a client toggling in a loop is refused (429) past it.
pub(crate) const MOVES_PER_MINUTE: u32 = 12;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Room {
    /// The rooms of `config`'s conditions.
    pub(crate) fn new(config: &study::StudyConfig) -> Room {
        Room {
            lobby: Mutex::new(Lobby::for_study(config)),
            places: Mutex::new(HashMap::new()),
            teams: Mutex::new(HashMap::new()),
            wake: Notify::new(),
            moves: crate::limiter::Limiter::per_minute(MOVES_PER_MINUTE),
        }
    }

    /// Where `id` stands, if they ever entered the room.
    pub(crate) fn place(&self, id: &ParticipantId) -> Option<Place> {
        lock(&self.places).get(id).cloned()
    }

    /// The server side of the in-turn group `members` (made on first use).
    pub(crate) fn team(&self, members: &[ParticipantId]) -> Arc<Team> {
        Arc::clone(lock(&self.teams).entry(members.to_vec()).or_default())
    }

    /// Takes a played group or fallback off the participant, so their next game waits afresh.
    pub(crate) fn clear(&self, id: &ParticipantId) {
        lock(&self.places).remove(id);
    }

    /// Applies the room's events to the participants' places.
    fn apply(&self, events: &[LobbyEvent]) {
        let mut places = lock(&self.places);
        for e in events {
            match e {
                LobbyEvent::Waiting {
                    participant, at, ..
                } => {
                    places.insert(participant.clone(), Place::Waiting { since: *at });
                }
                LobbyEvent::Grouped { members, .. } => {
                    let group = Arc::new(Group {
                        members: members.clone(),
                        game: AsyncMutex::new(None),
                    });
                    for (index, m) in members.iter().enumerate() {
                        let group = Arc::clone(&group);
                        places.insert(m.clone(), Place::Grouped { group, index });
                    }
                }
                LobbyEvent::Left { participant, .. } => {
                    places.insert(participant.clone(), Place::Left);
                }
                LobbyEvent::Fallback {
                    participant,
                    fallback,
                    ..
                } => {
                    let place = Place::Fallback {
                        fallback: fallback.clone(),
                    };
                    places.insert(participant.clone(), place);
                }
            }
        }
    }
}

/// Where a participant stands in the waiting room, as the page reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WaitState {
    /// Waiting for the rest of their group.
    Waiting,
    /// In a group: play now.
    Grouped,
    /// Their game is running: continue it (never a new arrival).
    Playing,
    /// Nobody came in time; the view's `fallback` says what they get.
    Fallback,
    /// They left the room.
    Left,
    /// Not in the room.
    None,
}

/// What the page shows while a participant waits.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct WaitView {
    /// Where the participant stands.
    pub state: WaitState,
    /// Milliseconds waited so far (or in all, once the wait is over).
    pub waited_ms: Millis,
    /// The wait before the fallback, in seconds.
    pub wait_s: u32,
    /// People per game, the participant included.
    pub group_size: usize,
    /// The fallback given (`robot:<name>`, `retry`, `end:<code>`), once it was.
    pub fallback: Option<String>,
}

/// The participant's journey now (blocking).
fn journey_of(study: &Study, id: &ParticipantId) -> Result<study::Journey, StudyError> {
    study
        .service
        .journey(id, now())?
        .ok_or(StudyError::NoSession)
}

/// The condition's pairing and the room to wait in when `id`'s current game needs the waiting
/// room: an evaluation game played by several people (unless an in-turn group plays it), or the
/// first training round of an in-turn condition, where its group forms.
pub(crate) fn pairing_for(
    study: &Study,
    id: &ParticipantId,
) -> Result<Option<(Pairing, String)>, StudyError> {
    let j = journey_of(study, id)?;
    let (Some(p), Some(req), Some(a)) = (
        condition_pairing(&j),
        j.game_request(),
        j.record().condition.as_ref(),
    ) else {
        return Ok(None);
    };
    Ok(match req.slot {
        Slot::Evaluation { .. } if j.training_group().is_none() => Some((p, a.condition.clone())),
        Slot::Training { game: 1, round: 1 } if p.in_turn() && j.record().group.is_none() => {
            Some((p, study::lobby::training_room(&a.condition)))
        }
        _ => None,
    })
}

/// The in-turn group that plays `id`'s current game with them (a training round or an
/// evaluation game), if they have one.
pub(crate) fn team_for(
    study: &Study,
    id: &ParticipantId,
) -> Result<Option<(Pairing, GroupRecord)>, StudyError> {
    let j = journey_of(study, id)?;
    let game = j
        .game_request()
        .is_some_and(|r| !matches!(r.slot, Slot::Tutorial));
    Ok(match (condition_pairing(&j), j.training_group()) {
        (Some(p), Some(g)) if game => Some((p, g.clone())),
        _ => None,
    })
}

/// The pairing of the journey's condition when its games need several people, whatever the stage.
fn condition_pairing(j: &study::Journey) -> Option<Pairing> {
    j.condition()?
        .pairing
        .clone()
        .filter(|p| p.group_size() >= 2)
}

/// The robots of a game that `humans` of the pairing's seats play; the other human seats get `fill`.
pub(crate) fn robots_for(p: &Pairing, humans: &[usize], fill: &str) -> Vec<String> {
    p.seats
        .iter()
        .enumerate()
        .filter(|(i, _)| !humans.contains(i))
        .map(|(_, s)| match s {
            Occupant::Human => fill.to_string(),
            Occupant::Robot(name) => name.clone(),
        })
        .collect()
}

impl Study {
    /// Joins (or, with `leave`, leaves) the waiting room of the participant's condition.
    pub async fn wait(
        self: &Arc<Self>,
        id: &ParticipantId,
        leave: bool,
    ) -> Result<WaitView, StudyError> {
        let running = self.settle_now(id).await?;
        let pid = id.clone();
        let (pairing, room) = self
            .blocking(move |s| pairing_for(s, &pid))
            .await?
            .ok_or_else(|| {
                StudyError::Refused("your current game is not one played with a partner".into())
            })?;
        if running {
            // Their game is being played (another tab, or back after leaving the page): joining
            // again would make them a new arrival, and could group them into a second game.
            return Ok(WaitView {
                state: WaitState::Playing,
                ..self.wait_view(id, &pairing)
            });
        }
        let place = self.room.place(id);
        let at = now();
        // Whether the call changes anything (a join or a leave, each a line in lobby.jsonl).
        let moves = if leave {
            matches!(place, Some(Place::Waiting { .. }))
        } else {
            match &place {
                // Already placed: asking again changes nothing (the page polls).
                Some(Place::Waiting { .. } | Place::Grouped { .. }) => false,
                Some(Place::Fallback { fallback }) => *fallback == Fallback::Retry,
                _ => true,
            }
        };
        if moves && !self.room.moves.allow(id.clone(), std::time::Instant::now()) {
            return Err(StudyError::TooFast(format!(
                "you joined and left the waiting room too often (at most {MOVES_PER_MINUTE} a \
                 minute); please wait a minute"
            )));
        }
        let events = {
            let mut lobby = lock(&self.room.lobby);
            match (moves, leave) {
                (false, _) => Ok(Vec::new()),
                (true, true) => lobby.leave(id, at),
                (true, false) => lobby.join(id.clone(), &room, at),
            }
        }
        .map_err(|e| StudyError::Refused(e.to_string()))?;
        self.room_events(events).await?;
        Ok(self.wait_view(id, &pairing))
    }

    /// The waiting room as the participant's page shows it.
    pub async fn wait_state(self: &Arc<Self>, id: &ParticipantId) -> Result<WaitView, StudyError> {
        self.settle_now(id).await?;
        let pid = id.clone();
        let placed = self.room.place(id).is_some();
        let pairing = self
            .blocking(move |s| {
                let j = journey_of(s, &pid)?;
                // A wait that ended (an in-turn group recorded, an `end:` fallback's completion)
                // no longer needs the room, but the page still sees how it ended until it plays.
                match pairing_for(s, &pid)? {
                    Some((p, _)) => Ok(Some(p)),
                    None if placed => Ok(condition_pairing(&j)),
                    None => Ok(None),
                }
            })
            .await?;
        match pairing {
            Some(p) => Ok(self.wait_view(id, &p)),
            None => Ok(WaitView {
                state: WaitState::None,
                waited_ms: 0,
                wait_s: 0,
                group_size: 1,
                fallback: None,
            }),
        }
    }

    /// Records the participant's last game if it ended and its watcher has not yet, so the room
    /// sees the game they are at now.
    /// Records the participant's game's end if it has ended; returns whether a game of theirs is
    /// still being played.
    async fn settle_now(self: &Arc<Self>, id: &ParticipantId) -> Result<bool, StudyError> {
        let slot = self.live_slot(id);
        let mut live = slot.lock().await;
        self.settle(&mut live, id).await?;
        Ok(live.game.is_some())
    }

    fn wait_view(&self, id: &ParticipantId, p: &Pairing) -> WaitView {
        let t = now();
        let (state, waited_ms, fallback) = match self.room.place(id) {
            None => (WaitState::None, 0, None),
            Some(Place::Waiting { since, .. }) => {
                (WaitState::Waiting, t.saturating_sub(since), None)
            }
            Some(Place::Grouped { .. }) => (WaitState::Grouped, 0, None),
            Some(Place::Fallback { fallback }) => {
                (WaitState::Fallback, p.wait_ms(), Some(fallback.to_string()))
            }
            Some(Place::Left) => (WaitState::Left, 0, None),
        };
        WaitView {
            state,
            waited_ms,
            wait_s: p.wait_s,
            group_size: p.group_size(),
            fallback,
        }
    }

    /// Records and applies the room's events (an `end:<code>` fallback ends the participant's
    /// journey), and tells the timer the deadlines may have moved.
    async fn room_events(self: &Arc<Self>, events: Vec<LobbyEvent>) -> Result<(), StudyError> {
        self.room.wake.notify_one();
        if events.is_empty() {
            return Ok(());
        }
        // Recorded (and an `end:` journey ended) before the places change, so a page that sees its
        // fallback finds its journey already at the completion.
        let logged = events.clone();
        let recorded = self
            .blocking(move |s| {
            s.service.log_lobby(&logged)?;
            for e in &logged {
                // An in-turn group formed: every member's record keeps it (and its seats).
                if let LobbyEvent::Grouped {
                    condition, members, ..
                } = e
                {
                    s.record_team(condition, members);
                }
            }
            // `end:<code>`: the journey ends here, so the page's next poll shows the completion.
            for e in &logged {
                if let LobbyEvent::Fallback {
                    participant,
                    fallback: Fallback::End(code),
                    at,
                    ..
                } = e
                {
                    if let Err(e) = s.service.no_partner(participant, code, *at) {
                        tracing::error!(%participant, "ending the journey without a partner: {}", report::Chain(&e));
                    }
                }
            }
            Ok(())
        })
        .await;
        // Applied even when recording failed: the room has moved on either way.
        self.room.apply(&events);
        self.journeys_moved.notify_waiters();
        recorded
    }

    /// Records a group formed in the room `room` in its members' journeys when it is an in-turn
    /// condition's training room (blocking: it writes their records).
    fn record_team(&self, room: &str, members: &[ParticipantId]) {
        let Some(p) = self.config.conditions.iter().find_map(|c| {
            let p = c.pairing.as_ref().filter(|p| p.in_turn())?;
            (study::lobby::training_room(&c.name) == room).then_some(p)
        }) else {
            return;
        };
        let seats: Vec<usize> = p.human_seats().into_iter().take(members.len()).collect();
        for m in members {
            let event = study::JourneyEvent::Grouped {
                members: members.to_vec(),
                seats: seats.clone(),
            };
            if let Err(e) = self.service.server_event(m, event, now()) {
                tracing::error!(participant = %m, "recording the group: {}", report::Chain(&e));
            }
        }
    }

    /// Starts the task that fires the room's fallbacks on time; it ends with the server.
    pub(crate) fn start_room_timer(self: &Arc<Self>) {
        let Ok(rt) = tokio::runtime::Handle::try_current() else {
            return; // no runtime (a unit test building the study): no timer
        };
        let weak: Weak<Study> = Arc::downgrade(self);
        let mut shutdown = self.app.registry.env().shutdown.clone();
        rt.spawn(async move {
            loop {
                let Some(study) = weak.upgrade() else { return };
                let next = lock(&study.room.lobby).next_deadline();
                let wake = study.room.wake.notified();
                let sleep = async {
                    match next {
                        Some(at) => {
                            let ms = at.saturating_sub(now());
                            tokio::time::sleep(std::time::Duration::from_millis(ms)).await
                        }
                        None => std::future::pending().await,
                    }
                };
                // Holding only a weak reference while asleep, so a dropped study ends the task.
                let study = Arc::downgrade(&study);
                tokio::select! {
                    _ = shutdown.changed() => return,
                    _ = wake => continue,
                    _ = sleep => {}
                }
                let Some(study) = study.upgrade() else { return };
                let events = lock(&study.room.lobby).expire(now());
                match events {
                    Ok(events) => {
                        if let Err(e) = study.room_events(events).await {
                            tracing::error!("recording waiting-room events: {}", report::Chain(&e));
                        }
                    }
                    Err(e) => tracing::error!("waiting room: {e}"),
                }
            }
        });
    }
}
