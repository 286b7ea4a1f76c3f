//! The people of a game: each one's [`Presence`] (socket, readiness, grace while away) and what their
//! connections' [`Control`] events do to it: attach, detach, start, and the pause and resume that follow.
//!
//! A game starts when every person has sent `start`, pauses while any of them is away, and resumes when
//! all are back; each change is a note in the log and a frame to the others.

use super::handle::Control;
use super::{Game, Status};
use crate::outbox::{self, Outgoing};
use crate::protocol::{self, now_ms, ResumeReason, ResumedMsg, ServerMsg, V};
use sessionlog::{NoteExtra, Num};
use tokio::time::{Instant, Interval};

/// One person's place in the game.
pub(super) struct Presence {
    /// Their player index.
    pub player: usize,
    /// Their open socket, if any.
    pub conn: Option<(u64, outbox::Sender)>,
    /// When the game ends unless they are back (set while they are away).
    pub grace_deadline: Option<Instant>,
    /// When they went away.
    pub away_at: Option<Instant>,
    /// They sent `start`.
    pub ready: bool,
}

impl Presence {
    pub fn new(player: usize) -> Presence {
        Presence {
            player,
            conn: None,
            grace_deadline: None,
            away_at: None,
            ready: false,
        }
    }
}

/// A connection note's `extra`: whose socket, and the wall clock.
fn on(conn: u64, player: usize) -> NoteExtra {
    NoteExtra {
        conn: Some(conn),
        player: Some(player),
        wall_ms: Some(now_ms()),
        ..NoteExtra::default()
    }
}

/// A note's `extra` with only the wall clock.
fn wall() -> NoteExtra {
    NoteExtra {
        wall_ms: Some(now_ms()),
        ..NoteExtra::default()
    }
}

impl Game {
    pub(super) fn control(&mut self, cmd: Control, ticks: &mut Option<Interval>) {
        match cmd {
            Control::Attach {
                conn,
                player,
                token,
                tx,
            } => self.attach(conn, player, &token, tx, ticks),
            Control::Detach {
                conn,
                player,
                reason,
            } => self.detach(conn, player, reason, ticks),
            Control::Start { conn, player } => self.start(conn, player, ticks),
            Control::Expire => {
                if !self.started && self.people.iter().all(|s| s.conn.is_none()) {
                    self.start_deadline = Some(Instant::now());
                }
            }
        }
    }

    fn presence(&mut self, player: usize) -> Option<&mut Presence> {
        self.people.iter_mut().find(|s| s.player == player)
    }

    /// The presence of `player` if `conn` is its open socket.
    fn presence_on(&mut self, player: usize, conn: u64) -> Option<&mut Presence> {
        self.presence(player)
            .filter(|s| s.conn.as_ref().map(|c| c.0) == Some(conn))
    }

    pub(super) fn all_connected(&self) -> bool {
        self.people.iter().all(|s| s.conn.is_some())
    }

    /// Tells the other people of a game of several that `player` dropped or came back.
    fn tell_partners(&mut self, player: usize, connected: bool) {
        if self.people.len() < 2 {
            return;
        }
        let grace_ms = if connected {
            0
        } else {
            self.spec.grace.as_millis() as u64
        };
        let frame = ServerMsg::Partner(protocol::PartnerMsg {
            v: V,
            player,
            connected,
            grace_ms,
        })
        .to_frame();
        self.send_all(|| Outgoing::Control(frame.clone()), Some(player));
    }

    fn attach(
        &mut self,
        conn: u64,
        player: usize,
        token: &str,
        tx: outbox::Sender,
        ticks: &mut Option<Interval>,
    ) {
        let Some(seat) = self.presence(player) else {
            tx.push(Outgoing::Close(4001, "not a person's seat in this game"));
            return;
        };
        let old = seat.conn.replace((conn, tx));
        let away = seat.away_at.take();
        seat.grace_deadline = None;
        if let Some((old, old_tx)) = old {
            old_tx.push(Outgoing::Close(4002, "replaced by a newer connection"));
            let extra = NoteExtra {
                old_conn: Some(old),
                conn: Some(conn),
                player: Some(player),
                ..NoteExtra::default()
            };
            self.note("replaced", None, &extra);
        }
        let welcome = self.welcome(token, player).to_frame();
        if let Some((_, tx)) = self.presence(player).and_then(|s| s.conn.as_ref()) {
            tx.push(Outgoing::Control(welcome));
        }
        let Some(at) = away else {
            self.note("connect", None, &on(conn, player));
            self.tell_partners(player, true);
            return;
        };
        let ms = at.elapsed().as_secs_f64() * 1000.0;
        let extra = NoteExtra {
            paused_ms: Some(ms),
            ..on(conn, player)
        };
        self.note("reconnect", None, &extra);
        self.tell_partners(player, true);
        if !self.all_connected() {
            return;
        }
        if let Some(at) = self.counters.paused_at.take() {
            self.counters.paused_ms += at.elapsed().as_secs_f64() * 1000.0;
        }
        if self.started {
            self.note("resume", None, &wall());
            let resumed = ServerMsg::Resumed(ResumedMsg {
                v: V,
                reason: ResumeReason::Reconnected,
            })
            .to_frame();
            self.send_all(|| Outgoing::Control(resumed.clone()), None);
            *ticks = Some(self.new_ticks());
            self.set_status();
        }
    }

    fn detach(&mut self, conn: u64, player: usize, reason: String, ticks: &mut Option<Interval>) {
        let grace = self.spec.grace;
        let Some(seat) = self.presence_on(player, conn) else {
            return; // an old, already replaced socket
        };
        seat.conn = None;
        seat.away_at = Some(Instant::now());
        seat.grace_deadline = Some(Instant::now() + grace);
        self.counters.disconnects += 1;
        self.counters.paused_at.get_or_insert_with(Instant::now);
        let extra = NoteExtra {
            grace_ms: Some(grace.as_millis() as u64),
            ..on(conn, player)
        };
        self.note("disconnect", Some(reason), &extra);
        self.tell_partners(player, false);
        if self.started && ticks.is_some() {
            *ticks = None;
            let extra = NoteExtra {
                player: Some(player),
                ..wall()
            };
            self.note("pause", Some("player disconnected".into()), &extra);
            self.set_status();
        }
    }

    fn start(&mut self, conn: u64, player: usize, ticks: &mut Option<Interval>) {
        if self.started {
            return;
        }
        let several = self.people.len() > 1;
        let Some(seat) = self.presence_on(player, conn).filter(|s| !s.ready) else {
            return;
        };
        seat.ready = true;
        if several {
            self.note("ready", None, &on(conn, player));
        }
        if !self.people.iter().all(|s| s.ready) {
            return;
        }
        self.started = true;
        self.start_deadline = None;
        self.note("start", None, &on(conn, player));
        if self.all_connected() {
            *ticks = Some(self.new_ticks());
        } else {
            self.note("pause", Some("player disconnected".into()), &wall());
        }
        self.set_status();
    }

    pub(super) fn set_status(&self) {
        let step = self.steps();
        let s = match (self.started, self.all_connected()) {
            (false, _) => Status::Waiting,
            (true, true) => Status::Running { step },
            (true, false) => Status::Paused { step },
        };
        // A step count alone wakes nobody: only a change of kind (waiting, running, paused) is
        // announced, so the tasks awaiting the end (every socket's, the registry's) do not wake every
        // tick; `GameHandle::status` still reads the latest step.
        self.status.send_if_modified(|old| {
            let announce = std::mem::discriminant(old) != std::mem::discriminant(&s);
            *old = s;
            announce
        });
    }

    fn welcome(&self, token: &str, player: usize) -> ServerMsg {
        ServerMsg::Welcome(protocol::Welcome {
            v: V,
            token: token.to_string(),
            game_id: self.id.clone(),
            player,
            layout: self.layout.clone(),
            horizon: self.spec.horizon,
            tick_ms: Num(self.spec.tick.as_secs_f64() * 1000.0),
            tick: self.steps(),
            state: self.kitchen.state_to_json(&self.state),
            score: Num(self.score),
            started: self.started,
            roles: self.spec.roles.clone(),
            people: self
                .people
                .iter()
                .map(|s| protocol::Person {
                    player: s.player,
                    connected: s.conn.is_some(),
                })
                .collect(),
        })
    }
}
