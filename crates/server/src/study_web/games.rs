//! A study game's life on the server: spawned from the journey's [`GameRequest`] when the page
//! asks (`play`), its log named in the participant's directory by the service, and its end
//! recorded by a watcher task (or by the next page request, whichever comes first).

use super::flow::{now, Live, Running, Study, StudyError, STUDY_LABEL};
use super::room::{robots_for, Place, Taught, TeamGame};
use crate::game::{GameHandle, Status};
use crate::spec::GameSpec;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::Ordering::SeqCst;
use std::sync::Arc;
use std::time::Duration;
use study::pairing::{Fallback, Pairing};
use study::record::GroupRecord;
use study::{GameEnd, GameRequest, JourneyEvent, ParticipantId, Slot};
use tokio::sync::Notify;

/// A game the registry could not start or seat.
fn game_error(e: crate::registry::RegistryError) -> StudyError {
    StudyError::Game(report::Chain(&e).to_string())
}

/// How long a member waits for the student of an in-turn round to reach it.
const READY: Duration = Duration::from_secs(3);

/// Why [`until_moved`] looks again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Look {
    /// The first look, on arrival.
    First,
    /// `moved` was told.
    Moved,
    /// The deadline passed: the last look.
    Deadline,
}

/// Runs `check` until it answers `Some`: at once, again each time `moved` is told, and a last
/// time at `deadline` (then `None` if still not). Each look's notification is taken before the
/// look, so a change between the look and the wait wakes the wait (is not lost).
async fn until_moved<T, F, Fut>(
    moved: &Notify,
    deadline: tokio::time::Instant,
    mut check: F,
) -> Result<Option<T>, StudyError>
where
    F: FnMut(Look) -> Fut,
    Fut: std::future::Future<Output = Result<Option<T>, StudyError>>,
{
    let mut look = Look::First;
    loop {
        let notified = moved.notified();
        if let Some(t) = check(look).await? {
            return Ok(Some(t));
        }
        if tokio::time::timeout_at(deadline, notified).await.is_err() {
            return check(Look::Deadline).await;
        }
        look = Look::Moved;
    }
}

/// A game with no student (not an in-turn round).
fn with_no_student(
    (handle, token, seat): (GameHandle, String, usize),
) -> (GameHandle, String, usize, Option<Taught>) {
    (handle, token, seat, None)
}

/// How old a never-opened ticket must be before a full server may expire it: a quarter of
/// `net.start_timeout_ms`, at most 10 s (the page opens its ticket at once).
fn unopened_grace(start_timeout: Duration) -> Duration {
    (start_timeout / 4).min(Duration::from_secs(10))
}

/// What the play page needs to open the game's websocket.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PlayTicket {
    /// The registry token for `/ws`.
    pub token: String,
    /// The game's id.
    pub game_id: String,
    /// The game's log name in the participant's directory.
    pub log: String,
}

impl Study {
    /// Starts (or finds) the current game; returns the token and game id for the play page. A game
    /// played with a partner needs the participant to have been grouped in the waiting room (or
    /// given a robot fallback there); the group's first member to ask spawns the one game.
    pub async fn play(self: &Arc<Self>, id: &ParticipantId) -> Result<PlayTicket, StudyError> {
        let slot = self.live_slot(id);
        let mut live = slot.lock().await;
        self.settle(&mut live, id).await?;
        let pid = id.clone();
        let (req, spec, pairing, team) = self
            .blocking(move |s| {
                let j = s
                    .service
                    .journey(&pid, now())?
                    .ok_or(StudyError::NoSession)?;
                let Some(req) = j.game_request() else {
                    return Err(StudyError::Refused(format!(
                        "there is no game at stage {}",
                        j.stage().name()
                    )));
                };
                let spec = s.spec_for(&req)?;
                let team = super::room::team_for(s, &pid)?;
                Ok((req, spec, super::room::pairing_for(s, &pid)?, team))
            })
            .await?;
        if let Some(r) = &live.game {
            if r.log == req.log {
                return Ok(PlayTicket {
                    token: r.token.clone(),
                    game_id: r.handle.id.clone(),
                    log: r.log.clone(),
                });
            }
        }
        let (handle, token, seat, student) = match (team, pairing) {
            (Some((p, group)), _) => self.in_turn(id, &req, spec, &p, &group).await?,
            (None, None) => with_no_student(self.solo(id, &mut live, spec).await?),
            (None, Some((p, _))) => {
                with_no_student(self.with_partners(id, &mut live, &req, spec, &p).await?)
            }
        };
        self.room.clear(id);
        let (pid, log, games_log) = (id.clone(), req.log.clone(), self.games_log(&handle.id));
        self.blocking(move |s| Ok(s.service.game_started(&pid, &log, &games_log, now())?))
            .await?;
        live.game = Some(Running {
            log: req.log.clone(),
            handle: handle.clone(),
            seat,
            token: token.clone(),
            student,
            issued: std::time::Instant::now(),
        });
        self.watch(id.clone(), handle.clone());
        Ok(PlayTicket {
            token,
            game_id: handle.id,
            log: req.log,
        })
    }

    /// Spawns `spec` in the participant's own registry session: (game, token, seat).
    async fn solo(
        &self,
        id: &ParticipantId,
        live: &mut Live,
        spec: GameSpec,
    ) -> Result<(GameHandle, String, usize), StudyError> {
        let token = match &live.token {
            Some(t) if self.app.registry.session(t).await.is_some() => t.clone(),
            _ => {
                let t = self.reserved_session(id)?;
                live.token = Some(t.clone());
                t
            }
        };
        let seat = spec.humans.first().copied().unwrap_or(0);
        let mut handle = self.app.registry.assign(&token, spec.clone()).await;
        if matches!(handle, Err(crate::registry::RegistryError::Full(_)))
            && self.expire_unopened(id).await
        {
            handle = self.app.registry.assign(&token, spec).await;
        }
        let handle = handle.map_err(game_error)?;
        Ok((handle, token, seat))
    }

    /// The server is full: ends other participants' tickets that were never opened (handed out at
    /// least [`unopened_grace`] ago, nobody connected, not started), so asking for games and
    /// never playing them cannot hold every place. Each such game ends as `start_timeout` and uses
    /// its participant's attempt. Returns whether a place was freed.
    async fn expire_unopened(&self, me: &ParticipantId) -> bool {
        let grace = unopened_grace(self.app.config.net.start_timeout());
        let tickets = self.unopened_tickets(me, grace);
        if tickets.is_empty() {
            return false;
        }
        for t in &tickets {
            t.expire_unopened();
        }
        let first = futures_util::future::select_all(tickets.iter().map(|t| Box::pin(t.ended())));
        if tokio::time::timeout(Duration::from_secs(1), first)
            .await
            .is_err()
        {
            return false; // every one of them was opened in the meantime
        }
        // The end status comes a moment before the place is counted free.
        let max = self.app.config.server.max_games;
        for _ in 0..100 {
            if self.app.registry.active_games() < max {
                return true;
            }
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
        false
    }

    fn reserved_session(&self, id: &ParticipantId) -> Result<String, StudyError> {
        self.app
            .registry
            .create_reserved_session(format!("{STUDY_LABEL}{id}"))
            .map_err(game_error)
    }

    /// The game of a pairing condition: the group's shared game at this member's seat, or the
    /// robot fallback's game; refused while the participant has neither.
    async fn with_partners(
        self: &Arc<Self>,
        id: &ParticipantId,
        live: &mut Live,
        req: &GameRequest,
        mut spec: GameSpec,
        p: &Pairing,
    ) -> Result<(GameHandle, String, usize), StudyError> {
        let humans = p.human_seats();
        match self.room.place(id) {
            Some(Place::Grouped { group, index }) => {
                let mut game = group.game.lock().await;
                if game.is_none() {
                    let seats = &humans[..group.members.len().min(humans.len())];
                    *game = Some(self.shared(spec, p, &group.members, seats).await?);
                }
                let (handle, tokens) = game
                    .as_ref()
                    .ok_or_else(|| StudyError::Game("the group's game is gone".into()))?;
                let token = tokens.get(index).cloned().unwrap_or_default();
                Ok((handle.clone(), token, humans[index.min(humans.len() - 1)]))
            }
            Some(Place::Fallback {
                fallback: Fallback::Robot(name),
                ..
            }) => {
                // At the first round of an in-turn training the participant trains alone, as
                // without pairing; in the evaluation the robot takes the missing people's seats.
                if !matches!(req.slot, Slot::Training { .. }) {
                    let me = if humans.contains(&req.human) {
                        req.human
                    } else {
                        humans[0]
                    };
                    spec.humans = vec![me];
                    spec.robots = robots_for(p, &[me], &name);
                }
                spec.meta.insert(
                    "fallback".into(),
                    serde_json::json!(format!("robot:{name}")),
                );
                self.solo(id, live, spec).await
            }
            Some(Place::Fallback {
                fallback: Fallback::End(code),
                ..
            }) => Err(StudyError::Refused(format!(
                "no partner could be found in time; thank you for taking part. Your completion \
                 code is {code}"
            ))),
            _ => Err(StudyError::Refused(
                "this game is played with a partner: wait for one in the waiting room first".into(),
            )),
        }
    }

    /// Spawns one game for `members`, member i at player index `seats[i]` (the other seats are the
    /// pairing's robots), from one member's spec; every member's pending record is told the game's
    /// real seed, their seat and the roles. Returns the game and every member's token.
    async fn shared(
        self: &Arc<Self>,
        mut spec: GameSpec,
        p: &Pairing,
        members: &[ParticipantId],
        seats: &[usize],
    ) -> Result<(GameHandle, Vec<String>), StudyError> {
        spec.humans = seats.to_vec();
        spec.robots = robots_for(p, seats, "");
        // By player index, as the human-trials export reads it (null for a robot).
        let mut by_seat = vec![serde_json::Value::Null; p.seats.len()];
        for (&seat, m) in seats.iter().zip(members) {
            if let Some(slot) = by_seat.get_mut(seat) {
                *slot = serde_json::json!(m);
            }
        }
        spec.meta
            .insert("participants".into(), serde_json::Value::Array(by_seat));
        let tokens = members
            .iter()
            .map(|m| self.reserved_session(m))
            .collect::<Result<Vec<_>, _>>()?;
        let seed = spec.seed.unwrap_or_default();
        let roles = spec
            .roles
            .as_ref()
            .map(|r| r.labels.clone())
            .unwrap_or_default();
        let handle = self
            .app
            .registry
            .assign_group(&tokens, spec)
            .await
            .map_err(game_error)?;
        // Every member, the spawner too: member i may not be at the seat their request planned.
        let all: Vec<(ParticipantId, usize)> = members
            .iter()
            .zip(seats)
            .map(|(m, &seat)| (m.clone(), seat))
            .collect();
        self.blocking(move |s| {
            for (m, human) in all {
                let roles = roles.clone();
                let event = JourneyEvent::SharedGame { seed, human, roles };
                if let Err(e) = s.service.server_event(&m, event, now()) {
                    tracing::warn!(participant = %m, "recording the shared game: {}", report::Chain(&e));
                }
            }
            Ok(())
        })
        .await?;
        Ok((handle, tokens))
    }

    /// The current game of an in-turn group: one shared game per round, spawned by the first
    /// member who asks, from the student's request in a training round (their teacher chose the
    /// roles) or the asker's in the evaluation. Returns (game, token, seat, the student).
    async fn in_turn(
        self: &Arc<Self>,
        id: &ParticipantId,
        req: &GameRequest,
        spec: GameSpec,
        p: &Pairing,
        group: &GroupRecord,
    ) -> Result<(GameHandle, String, usize, Option<Taught>), StudyError> {
        let team = self.room.team(&group.members);
        {
            let mut games = team.games.lock().await;
            // Ended rounds are done with (each member's own `Running` keeps what settling needs),
            // so a long study's teams do not grow a game per round.
            games
                .retain(|log, g| *log == req.log || !matches!(g.handle.status(), Status::Ended(_)));
            if let Some(g) = games.get(&req.log) {
                return Ok(Self::seat_in(g, group, req));
            }
        }
        // Every member must be at this game, so each record can take the shared settings. The
        // team's lock is not held while waiting: the others' requests go on meanwhile.
        let others = self.ready(id, &group.members, &req.log).await?;
        let mut games = team.games.lock().await;
        // Another member may have spawned the round while this one waited.
        if !games.contains_key(&req.log) {
            let (spec, student) = match (&req.slot, &req.student) {
                (Slot::Training { .. }, Some(sid)) => {
                    let sreq = match others.iter().find(|(m, _)| m == sid) {
                        Some((_, r)) => r.clone(),
                        None => req.clone(),
                    };
                    let seat = group
                        .members
                        .iter()
                        .position(|m| m == sid)
                        .and_then(|i| group.seats.get(i).copied())
                        .unwrap_or(sreq.human);
                    let student = Taught {
                        id: sid.clone(),
                        seat,
                        log: sreq.log.clone(),
                    };
                    let spec = if sid == id {
                        spec
                    } else {
                        self.blocking(move |s| s.spec_for(&sreq)).await?
                    };
                    (spec, Some(student))
                }
                _ => (spec, None),
            };
            let (handle, tokens) = self.shared(spec, p, &group.members, &group.seats).await?;
            games.insert(
                req.log.clone(),
                TeamGame {
                    handle,
                    tokens,
                    student,
                },
            );
        }
        Ok(Self::seat_in(&games[&req.log], group, req))
    }

    /// This member's place in the team's round `g`: (game, token, seat, the student).
    fn seat_in(
        g: &TeamGame,
        group: &GroupRecord,
        req: &GameRequest,
    ) -> (GameHandle, String, usize, Option<Taught>) {
        let token = g.tokens.get(group.index).cloned().unwrap_or_default();
        let seat = group.seats.get(group.index).copied().unwrap_or(req.human);
        (g.handle.clone(), token, seat, g.student.clone())
    }

    /// The other members' requests for the game `log`, waiting up to [`READY`] for their
    /// journeys to reach it (their last game's end may still be being recorded). When one is not
    /// there by then, the group has lost its pace: `id` goes on alone (the group breaks up for them).
    async fn ready(
        self: &Arc<Self>,
        id: &ParticipantId,
        members: &[ParticipantId],
        log: &str,
    ) -> Result<Vec<(ParticipantId, GameRequest)>, StudyError> {
        let others: Vec<ParticipantId> = members.iter().filter(|m| *m != id).cloned().collect();
        let deadline = tokio::time::Instant::now() + READY;
        let found = until_moved(&self.journeys_moved, deadline, move |_| {
            let ids = others.clone();
            let log = log.to_string();
            self.blocking(move |s| {
                let mut found = Vec::new();
                for m in ids {
                    let req = s.service.journey(&m, now())?.and_then(|j| j.game_request());
                    match req {
                        Some(r) if r.log == log => found.push((m, r)),
                        _ => return Ok(None),
                    }
                }
                Ok(Some(found))
            })
        })
        .await?;
        if let Some(found) = found {
            return Ok(found);
        }
        let pid = id.clone();
        self.blocking(move |s| {
            let reason = "the partner was not at the same game".to_string();
            s.service
                .server_event(&pid, JourneyEvent::PartnerGone { reason }, now())?;
            Ok(())
        })
        .await?;
        Err(StudyError::Refused(
            "your partner is not at this game, so you go on alone: press play again".into(),
        ))
    }

    /// The game server's spec for a study game: the study's layout, robot, seed, roles and meta.
    fn spec_for(&self, req: &GameRequest) -> Result<GameSpec, StudyError> {
        let kitchen = self.kitchen(&req.layout)?;
        Ok(GameSpec {
            kitchen,
            horizon: req.horizon,
            tick: Duration::from_millis(req.tick_ms),
            humans: vec![req.human],
            robots: req.robots(),
            seed: Some(req.seed),
            // Every state in the log: the export's steps table reads them.
            state_every: 1,
            grace: self.app.config.net.grace(),
            start_timeout: self.app.config.net.start_timeout(),
            roles: Some(crate::protocol::Roles {
                labels: req.roles.clone(),
                title: Some(req.title.clone()),
                instruction: Some(req.instruction.clone()),
            }),
            meta: req.meta.clone(),
        })
    }

    fn games_log(&self, game_id: &str) -> PathBuf {
        self.app
            .registry
            .env()
            .games_dir
            .join(format!("{game_id}.jsonl"))
    }

    /// Records the game's end once it has ended.
    fn watch(self: &Arc<Self>, id: ParticipantId, handle: GameHandle) {
        self.watchers.fetch_add(1, SeqCst);
        let study = Arc::clone(self);
        tokio::spawn(async move {
            handle.ended().await;
            let slot = study.live_slot(&id);
            let mut live = slot.lock().await;
            if let Err(e) = study.settle(&mut live, &id).await {
                tracing::error!(participant = %id, "recording the game's end: {}", report::Chain(&e));
            }
            drop(live);
            study.watchers.fetch_sub(1, SeqCst);
            study.watchers_done.notify_waiters();
        });
    }

    /// If the participant's game has ended, has the service record it (reading its log, computing
    /// the outcome; the service does nothing if the journey is past it already).
    pub(crate) async fn settle(
        self: &Arc<Self>,
        live: &mut Live,
        id: &ParticipantId,
    ) -> Result<(), StudyError> {
        let Some(r) = &live.game else {
            return Ok(());
        };
        if !matches!(r.handle.status(), Status::Ended(_)) {
            return Ok(());
        }
        let ended = r.handle.ended().await;
        let ending = ended.for_player(r.seat);
        let (log, games_log) = (r.log.clone(), self.games_log(&r.handle.id));
        // A partner round follows the student's: the student's end is recorded first.
        let student = r
            .student
            .clone()
            .filter(|t| t.id != *id)
            .map(|t| (ended.for_player(t.seat), t));
        let in_team = r.student.is_some() || self.in_team(id).await?;
        live.game = None;
        let pid = id.clone();
        let end = GameEnd {
            reason: ending.reason,
            steps: ending.steps,
            games_log,
        };
        self.blocking(move |s| {
            let kitchens = |name: &str| s.kitchen(name).map_err(|e| e.to_string());
            if let Some((theirs, t)) = student {
                let end = GameEnd {
                    reason: theirs.reason,
                    steps: theirs.steps,
                    games_log: end.games_log.clone(),
                };
                s.service
                    .game_ended(&t.id, &t.log, &end, &kitchens, &s.cache, now())?;
            }
            s.service
                .game_ended(&pid, &log, &end, &kitchens, &s.cache, now())?;
            // Someone of an in-turn group left for good (or never came): the group breaks up, and
            // each member trains alone with the robot teacher from here on.
            use sessionlog::EndReason::{DisconnectTimeout, PartnerLeft, StartTimeout};
            if in_team && matches!(end.reason, PartnerLeft | DisconnectTimeout | StartTimeout) {
                let reason = end.reason.to_string();
                s.service
                    .server_event(&pid, JourneyEvent::PartnerGone { reason }, now())?;
            }
            Ok(())
        })
        .await?;
        // A member of an in-turn round may be waiting for this journey to reach the next game.
        self.journeys_moved.notify_waiters();
        Ok(())
    }

    /// Whether `id` plays with an in-turn group now.
    async fn in_team(self: &Arc<Self>, id: &ParticipantId) -> Result<bool, StudyError> {
        let pid = id.clone();
        self.blocking(move |s| {
            Ok(s.service
                .journey(&pid, now())?
                .is_some_and(|j| j.training_group().is_some()))
        })
        .await
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Runs `until_moved` with `answers` (one per look, `true` = every member is there) and
    /// returns what it found and the looks it took. `arrive` is the look after which a member's
    /// journey moves (the server tells `moved`), raced against the wait the way a real arrival
    /// is: between that look and the wait.
    async fn looks(
        answers: &[bool],
        arrive: &[usize],
        deadline: tokio::time::Instant,
    ) -> (Option<usize>, Vec<Look>) {
        let moved = Notify::new();
        let seen = Mutex::new(Vec::new());
        let found = until_moved(&moved, deadline, |look| {
            let mut seen = seen.lock().unwrap();
            seen.push(look);
            let n = seen.len();
            let there = answers.get(n - 1).copied().unwrap_or(false);
            if arrive.contains(&n) {
                moved.notify_waiters();
            }
            std::future::ready(Ok(there.then_some(n)))
        })
        .await
        .unwrap();
        (found, seen.into_inner().unwrap())
    }

    /// The first member's look finds the partner not there yet, and the partner arrives right
    /// after it, before the wait: the wait must still wake (a lost wake-up would sleep to the
    /// deadline and find them only at its last look).
    #[tokio::test]
    async fn an_arrival_just_after_the_look_wakes_the_wait() {
        let deadline = tokio::time::Instant::now() + READY;
        let (found, seen) = looks(&[false, true], &[1], deadline).await;
        assert_eq!(found, Some(2));
        assert_eq!(seen, [Look::First, Look::Moved], "woken by the arrival");
    }

    /// Each move looks again, until every member is there.
    #[tokio::test]
    async fn every_move_looks_again() {
        let deadline = tokio::time::Instant::now() + READY;
        let (found, seen) = looks(&[false, false, true], &[1, 2], deadline).await;
        assert_eq!(found, Some(3));
        assert_eq!(seen, [Look::First, Look::Moved, Look::Moved]);
    }

    /// A member who never arrives: one look at once and a last one at the deadline, then none.
    #[tokio::test]
    async fn a_member_who_never_arrives_is_given_up_at_the_deadline() {
        let (found, seen) = looks(&[false, false], &[], tokio::time::Instant::now()).await;
        assert_eq!(found, None);
        assert_eq!(seen, [Look::First, Look::Deadline]);
        // Found at the last look: still in time.
        let (found, seen) = looks(&[false, true], &[], tokio::time::Instant::now()).await;
        assert_eq!((found, seen), (Some(2), vec![Look::First, Look::Deadline]));
    }
}
