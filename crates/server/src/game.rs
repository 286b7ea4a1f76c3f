//! One game: its own tokio task, ticking at a fixed period, authoritative over the state.
//!
//! The task owns the state, the robots and the log. Connections talk to it through a [`GameHandle`]:
//! each person's latest key goes into their own one-slot mailbox ([`Shared::input`], the newest key
//! overwrites an unread one, so keys cannot pile up), control events (attach, detach, start) through a
//! small channel. A game may have several people ([`GameSpec::humans`]): it starts when all of them
//! have sent `start`, pauses while any of them is away, and ends when one stays away past the grace
//! (the end names who left; the others are told `partner_left`).
//! Each tick takes whatever key is in the slot (none = stay), asks the robots for what they prepared
//! off the tick path, steps the kitchen once, logs the step, sends the state, and asks the robots to
//! think about the new state.
//!
//! Ticks come from `tokio::time::interval` with `MissedTickBehavior::Skip`: a late tick still advances
//! exactly one step, and the schedule stays anchored to its start, so a game of `horizon` steps lasts
//! `horizon` ticks of play however the ticks were served.

use crate::logfile::GameLog;
use crate::metrics::Metrics;
use crate::outbox::{self, Outgoing};
use crate::protocol::{self, now_ms, EndMsg, ResumeReason, ResumedMsg, ServerMsg, StateMsg, V};
use crate::robot::{Miss, Robots};
use crate::spec::GameSpec;
use bots::Rng;
use kitchen::{Action, Kitchen, State, StepInfo};
use rand::SeedableRng;
use serde_json::json;
use sessionlog::input::{KeyRecord, RttRecord};
use sessionlog::num::nums;
use sessionlog::{EndReason, Num};
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use tokio::sync::{mpsc, watch};
use tokio::time::{Instant, Interval, MissedTickBehavior};

/// What connections tell the game.
#[derive(Debug)]
pub(crate) enum Control {
    /// A socket for this game's player is open; frames for it go to `tx`.
    Attach {
        conn: u64,
        player: usize,
        token: String,
        tx: outbox::Sender,
    },
    /// That socket closed.
    Detach {
        conn: u64,
        player: usize,
        reason: String,
    },
    /// The player sent `start`.
    Start { conn: u64, player: usize },
    /// Someone else needs the place: end now with `start_timeout` if nobody has started the game
    /// and no socket is open on it (an unopened study ticket); otherwise ignored.
    Expire,
}

/// The player's key as it arrived, waiting for the next tick.
#[derive(Clone, Debug)]
pub(crate) struct Key {
    pub seq: u64,
    pub action: Action,
    pub client_time: f64,
    pub recv_ms: f64,
    pub conn: u64,
}

impl Key {
    /// The key as the step record keeps it.
    fn record(&self, player: Option<usize>, superseded: u32) -> KeyRecord {
        KeyRecord {
            player,
            seq: self.seq,
            client_time: self.client_time,
            recv_ms: round3(self.recv_ms),
            conn: self.conn,
            superseded,
        }
    }
}

/// What one person's connections write and the game task reads, without a channel.
#[derive(Default)]
pub(crate) struct Shared {
    /// The latest key not yet applied.
    pub input: Mutex<Option<Key>>,
    /// Keys overwritten before a tick applied them (reset each tick).
    pub superseded: AtomicU32,
    /// Round-trip times (ms) measured since the last tick; a few at most, extra ones are dropped.
    pub rtt_ms: Mutex<Vec<f64>>,
}

impl Shared {
    /// Puts a key in the slot, replacing an unread one.
    pub fn put_key(&self, key: Key) {
        let mut slot = self.input.lock().unwrap_or_else(|p| p.into_inner());
        if slot.replace(key).is_some() {
            self.superseded.fetch_add(1, Relaxed);
        }
    }

    /// Records a round-trip time.
    pub fn put_rtt(&self, ms: f64) {
        let mut v = self.rtt_ms.lock().unwrap_or_else(|p| p.into_inner());
        if v.len() < 16 {
            v.push(ms);
        }
    }
}

/// Where a game is in its life.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Waiting for every person's `start`.
    Waiting,
    /// Ticking.
    Running {
        /// Steps taken.
        step: u32,
    },
    /// Paused because a person's connection dropped.
    Paused {
        /// Steps taken.
        step: u32,
    },
    /// Over; the end record is written.
    Ended(Ending),
}

/// How a game ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Ending {
    /// Why it ended.
    pub reason: EndReason,
    /// Steps played.
    pub steps: u32,
    /// Team score.
    pub score: f64,
    /// Player indices whose person stayed away past the grace (empty unless someone left).
    pub left: Vec<usize>,
}

impl Ending {
    /// An ending without anyone having left.
    pub fn new(reason: EndReason, steps: u32, score: f64) -> Ending {
        Ending {
            reason,
            steps,
            score,
            left: Vec::new(),
        }
    }

    /// The ending as the person at `player` sees it: `partner_left` when someone else left.
    pub fn for_player(&self, player: usize) -> Ending {
        let mut e = self.clone();
        if !e.left.is_empty() && !e.left.contains(&player) {
            e.reason = EndReason::PartnerLeft;
        }
        e
    }

    /// The `end` message.
    pub fn to_frame(&self) -> String {
        ServerMsg::End(EndMsg {
            v: V,
            reason: self.reason,
            score: Num(self.score),
            steps: self.steps,
            left: self.left.clone(),
        })
        .to_frame()
    }
}

/// The game's latest state, published every tick for watchers (the study admin's live view).
#[derive(Clone, Debug)]
pub struct LiveState {
    /// Steps taken.
    pub tick: u32,
    /// Team score so far.
    pub score: f64,
    /// The kitchen state (updated in place with `State::clone_from`, so publishing never allocates).
    pub state: State,
}

/// A running (or finished) game, as connections and the registry see it. Cheap to clone.
#[derive(Clone)]
pub struct GameHandle {
    /// Server-generated id; also the log's file name.
    pub id: String,
    pub(crate) ctrl: mpsc::Sender<Control>,
    /// Each player index's mailbox (only people's are used).
    shared: Arc<[Shared]>,
    status: watch::Receiver<Status>,
    live: watch::Receiver<LiveState>,
}

impl GameHandle {
    /// The game's latest state (the start state before the first tick).
    pub fn live(&self) -> LiveState {
        self.live.borrow().clone()
    }

    /// The mailbox of the person at `player` (`None` past the last index).
    pub(crate) fn input(&self, player: usize) -> Option<&Shared> {
        self.shared.get(player)
    }

    /// The game's current status.
    pub fn status(&self) -> Status {
        self.status.borrow().clone()
    }

    /// Asks the game to end now (reason `start_timeout`) if it has not started and no socket is
    /// open on it; a started or opened game ignores it. See [`GameHandle::ended`] for the outcome.
    pub fn expire_unopened(&self) {
        let _ = self.ctrl.try_send(Control::Expire);
    }

    /// Waits until the game has ended and written its end record.
    pub async fn ended(&self) -> Ending {
        let mut rx = self.status.clone();
        loop {
            if let Status::Ended(e) = &*rx.borrow_and_update() {
                return e.clone();
            }
            if rx.changed().await.is_err() {
                // The task is gone without an end status (it panicked).
                return Ending::new(EndReason::Aborted, 0, 0.0);
            }
        }
    }
}

/// What every game of a server shares: where logs go, the counters, the shutdown signal.
#[derive(Clone)]
pub struct GameEnv {
    /// `<data>/games`, where `<game_id>.jsonl` logs are created.
    pub games_dir: std::path::PathBuf,
    /// Server counters.
    pub metrics: Arc<Metrics>,
    /// Becomes `true` when the server shuts down.
    pub shutdown: watch::Receiver<bool>,
}

/// Why a game could not start.
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// The spec is not playable.
    #[error(transparent)]
    Spec(#[from] crate::spec::SpecError),
    /// The layout is over [`layouts::MAX_SERVED_CELLS`].
    #[error("{0}")]
    TooBig(String),
    /// The log could not be created.
    #[error("creating the game log")]
    Log(#[from] std::io::Error),
}

/// Starts a game task for `spec`; it waits for its player to attach and send `start`.
pub async fn spawn_game(spec: GameSpec, env: &GameEnv) -> Result<GameHandle, SpawnError> {
    spec.check_players()?;
    layouts::check_served_size(spec.kitchen.layout()).map_err(SpawnError::TooBig)?;
    // Building a planner can take a while on a big layout: not on an async worker.
    let (spec, agents) = tokio::task::spawn_blocking(move || {
        let agents = spec.build_robots();
        (spec, agents)
    })
    .await
    .map_err(|e| std::io::Error::other(format!("building the robots panicked: {e}")))?;
    let agents = agents?;
    // Below 2^53, so the seed survives JSON readers that hold numbers as doubles (JS, jq).
    let seed = spec.seed.unwrap_or_else(|| rand::random::<u64>() >> 11);
    let id = new_game_id();
    let kitchen = Arc::clone(&spec.kitchen);
    let state = kitchen.start_state();
    let log = GameLog::create(&env.games_dir, &id, &spec, seed, &state)?;
    let mut robots = Robots::new(Arc::clone(&kitchen), agents, Rng::seed_from_u64(seed));
    robots.request(&state);
    let (ctrl_tx, ctrl_rx) = mpsc::channel(16);
    let (status_tx, status_rx) = watch::channel(Status::Waiting);
    let (live_tx, live_rx) = watch::channel(LiveState {
        tick: state.timestep,
        score: 0.0,
        state: state.clone(),
    });
    let n = kitchen.num_players();
    let shared: Arc<[Shared]> = (0..n).map(|_| Shared::default()).collect();
    let seats = spec.humans.iter().map(|&p| Seat::new(p)).collect();
    let game = Game {
        id: id.clone(),
        layout: protocol::LayoutMsg::of(kitchen.layout()),
        kitchen,
        state,
        info: StepInfo::default(),
        joint: vec![Action::Stay; n],
        log,
        robots,
        shared: Arc::clone(&shared),
        seats,
        left: Vec::new(),
        start_deadline: Some(Instant::now() + spec.start_timeout),
        started: false,
        score: 0.0,
        status: status_tx,
        live: live_tx,
        metrics: Arc::clone(&env.metrics),
        counters: Counters::default(),
        spec,
    };
    env.metrics.games_started.fetch_add(1, Relaxed);
    tokio::spawn(game.run(ctrl_rx, env.shutdown.clone()));
    Ok(GameHandle {
        id,
        ctrl: ctrl_tx,
        shared,
        status: status_rx,
        live: live_rx,
    })
}

/// A fresh id: wall-clock milliseconds and 32 random bits, `[0-9a-z-]` only (it names a file).
fn new_game_id() -> String {
    let ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis())
        .unwrap_or(0);
    format!("g{ms}-{:08x}", rand::random::<u32>())
}

/// Per-game tallies that go into the end record's `extra`.
#[derive(Default)]
struct Counters {
    robot_late: u32,
    frames_dropped: u32,
    disconnects: u32,
    paused_ms: f64,
    paused_at: Option<Instant>,
}

/// One person's place in the game.
struct Seat {
    /// Their player index.
    player: usize,
    /// Their open socket, if any.
    conn: Option<(u64, outbox::Sender)>,
    /// When the game ends unless they are back (set while they are away).
    grace_deadline: Option<Instant>,
    /// When they went away.
    away_at: Option<Instant>,
    /// They sent `start`.
    ready: bool,
}

impl Seat {
    fn new(player: usize) -> Seat {
        Seat {
            player,
            conn: None,
            grace_deadline: None,
            away_at: None,
            ready: false,
        }
    }
}

struct Game {
    id: String,
    spec: GameSpec,
    kitchen: Arc<Kitchen>,
    layout: protocol::LayoutMsg,
    state: State,
    info: StepInfo,
    joint: Vec<Action>,
    log: GameLog,
    robots: Robots,
    shared: Arc<[Shared]>,
    /// The people, in player order.
    seats: Vec<Seat>,
    /// Who stayed away past the grace (set when that ends the game).
    left: Vec<usize>,
    /// When the game gives up waiting for `start`; cleared once it starts.
    start_deadline: Option<Instant>,
    started: bool,
    score: f64,
    status: watch::Sender<Status>,
    live: watch::Sender<LiveState>,
    metrics: Arc<Metrics>,
    counters: Counters,
}

impl Game {
    async fn run(mut self, mut ctrl: mpsc::Receiver<Control>, mut shutdown: watch::Receiver<bool>) {
        let mut ticks: Option<Interval> = None;
        let reason = loop {
            if *shutdown.borrow() {
                break EndReason::Shutdown;
            }
            let tick = async {
                match ticks.as_mut() {
                    Some(i) => i.tick().await,
                    None => std::future::pending().await,
                }
            };
            let grace_at = self.seats.iter().filter_map(|s| s.grace_deadline).min();
            let grace = async move {
                match grace_at {
                    Some(d) => tokio::time::sleep_until(d).await,
                    None => std::future::pending().await,
                }
            };
            let start = async {
                match self.start_deadline {
                    Some(d) => tokio::time::sleep_until(d).await,
                    None => std::future::pending().await,
                }
            };
            tokio::select! {
                biased;
                _ = shutdown.changed() => break EndReason::Shutdown,
                cmd = ctrl.recv() => match cmd {
                    Some(cmd) => self.control(cmd, &mut ticks),
                    None => break EndReason::Shutdown,
                },
                scheduled = tick => {
                    if let Err(e) = self.tick(scheduled) {
                        tracing::error!(game = %self.id, "writing the log failed: {e}");
                        break EndReason::LogError;
                    }
                    if self.state.timestep >= self.spec.horizon {
                        break EndReason::Horizon;
                    }
                }
                _ = grace => {
                    let now = Instant::now();
                    self.left = self
                        .seats
                        .iter()
                        .filter(|s| s.grace_deadline.is_some_and(|d| d <= now))
                        .map(|s| s.player)
                        .collect();
                    break EndReason::DisconnectTimeout;
                }
                _ = start => break EndReason::StartTimeout,
            }
        };
        self.finish(reason).await;
    }

    fn steps(&self) -> u32 {
        self.state.timestep
    }

    fn new_ticks(&self) -> Interval {
        let tick = self.spec.tick;
        let mut i = tokio::time::interval_at(Instant::now() + tick, tick);
        i.set_missed_tick_behavior(MissedTickBehavior::Skip);
        i
    }

    fn note(&mut self, kind: &str, message: Option<String>, extra: serde_json::Value) {
        if let Err(e) = self.log.note(kind, message, extra) {
            tracing::error!(game = %self.id, "writing a note failed: {e}");
        }
    }

    /// Queues `frame` for every open connection, or for every one but `except`'s.
    fn send_all(&mut self, frame: impl Fn() -> Outgoing, except: Option<usize>) {
        for seat in self.seats.iter().filter(|s| Some(s.player) != except) {
            if let Some((_, tx)) = &seat.conn {
                push(&mut self.counters, &self.metrics, tx, frame());
            }
        }
    }

    /// Tells the other people of a game of several that `player` dropped or came back.
    fn tell_partners(&mut self, player: usize, connected: bool) {
        if self.seats.len() < 2 {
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

    fn seat(&mut self, player: usize) -> Option<&mut Seat> {
        self.seats.iter_mut().find(|s| s.player == player)
    }

    /// The seat of `player` if `conn` is its open socket.
    fn seat_on(&mut self, player: usize, conn: u64) -> Option<&mut Seat> {
        self.seat(player)
            .filter(|s| s.conn.as_ref().map(|c| c.0) == Some(conn))
    }

    fn all_connected(&self) -> bool {
        self.seats.iter().all(|s| s.conn.is_some())
    }

    fn control(&mut self, cmd: Control, ticks: &mut Option<Interval>) {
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
                if !self.started && self.seats.iter().all(|s| s.conn.is_none()) {
                    self.start_deadline = Some(Instant::now());
                }
            }
        }
    }

    fn attach(
        &mut self,
        conn: u64,
        player: usize,
        token: &str,
        tx: outbox::Sender,
        ticks: &mut Option<Interval>,
    ) {
        let Some(seat) = self.seat(player) else {
            tx.push(Outgoing::Close(4001, "not a person's seat in this game"));
            return;
        };
        let old = seat.conn.replace((conn, tx));
        let away = seat.away_at.take();
        seat.grace_deadline = None;
        if let Some((old, old_tx)) = old {
            old_tx.push(Outgoing::Close(4002, "replaced by a newer connection"));
            self.note(
                "replaced",
                None,
                json!({"old_conn": old, "conn": conn, "player": player}),
            );
        }
        let welcome = self.welcome(token, player).to_frame();
        if let Some((_, tx)) = self.seat(player).and_then(|s| s.conn.as_ref()) {
            tx.push(Outgoing::Control(welcome));
        }
        let Some(at) = away else {
            self.note(
                "connect",
                None,
                json!({"conn": conn, "player": player, "wall_ms": now_ms()}),
            );
            self.tell_partners(player, true);
            return;
        };
        let ms = at.elapsed().as_secs_f64() * 1000.0;
        self.note(
            "reconnect",
            None,
            json!({"conn": conn, "player": player, "paused_ms": ms, "wall_ms": now_ms()}),
        );
        self.tell_partners(player, true);
        if !self.all_connected() {
            return;
        }
        if let Some(at) = self.counters.paused_at.take() {
            self.counters.paused_ms += at.elapsed().as_secs_f64() * 1000.0;
        }
        if self.started {
            self.note("resume", None, json!({"wall_ms": now_ms()}));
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
        let Some(seat) = self.seat_on(player, conn) else {
            return; // an old, already replaced socket
        };
        seat.conn = None;
        seat.away_at = Some(Instant::now());
        seat.grace_deadline = Some(Instant::now() + grace);
        self.counters.disconnects += 1;
        self.counters.paused_at.get_or_insert_with(Instant::now);
        let grace_ms = grace.as_millis() as u64;
        self.note(
            "disconnect",
            Some(reason),
            json!({"conn": conn, "player": player, "grace_ms": grace_ms, "wall_ms": now_ms()}),
        );
        self.tell_partners(player, false);
        if self.started && ticks.is_some() {
            *ticks = None;
            self.note(
                "pause",
                Some("player disconnected".into()),
                json!({"player": player, "wall_ms": now_ms()}),
            );
            self.set_status();
        }
    }

    fn start(&mut self, conn: u64, player: usize, ticks: &mut Option<Interval>) {
        if self.started {
            return;
        }
        let several = self.seats.len() > 1;
        let Some(seat) = self.seat_on(player, conn).filter(|s| !s.ready) else {
            return;
        };
        seat.ready = true;
        if several {
            self.note(
                "ready",
                None,
                json!({"conn": conn, "player": player, "wall_ms": now_ms()}),
            );
        }
        if !self.seats.iter().all(|s| s.ready) {
            return;
        }
        self.started = true;
        self.start_deadline = None;
        self.note(
            "start",
            None,
            json!({"conn": conn, "player": player, "wall_ms": now_ms()}),
        );
        if self.all_connected() {
            *ticks = Some(self.new_ticks());
        } else {
            self.note(
                "pause",
                Some("player disconnected".into()),
                json!({"wall_ms": now_ms()}),
            );
        }
        self.set_status();
    }

    fn set_status(&self) {
        let step = self.steps();
        let s = match (self.started, self.all_connected()) {
            (false, _) => Status::Waiting,
            (true, true) => Status::Running { step },
            (true, false) => Status::Paused { step },
        };
        self.status.send_replace(s);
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
                .seats
                .iter()
                .map(|s| protocol::Person {
                    player: s.player,
                    connected: s.conn.is_some(),
                })
                .collect(),
        })
    }

    /// One step. Only the log write can fail.
    fn tick(&mut self, scheduled: Instant) -> std::io::Result<()> {
        let fired = Instant::now();
        let wall = now_ms();
        let late = fired.saturating_duration_since(scheduled);
        self.metrics.tick_lateness.record(late);

        self.joint.fill(Action::Stay);
        let several = self.seats.len() > 1;
        let mut keys = Vec::new();
        let mut rtts = Vec::new();
        for seat in &self.seats {
            let (p, shared) = (seat.player, &self.shared[seat.player]);
            let key = shared
                .input
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take();
            let superseded = shared.superseded.swap(0, Relaxed);
            let ms = std::mem::take(&mut *shared.rtt_ms.lock().unwrap_or_else(|e| e.into_inner()));
            if let Some(k) = key {
                self.joint[p] = k.action;
                keys.push((p, k.record(several.then_some(p), superseded)));
            }
            if !ms.is_empty() {
                rtts.push(RttRecord {
                    player: p,
                    ms: ms.into_iter().map(round3).collect(),
                });
            }
        }
        let (thought, robot_miss) = match self.robots.take(self.state.timestep) {
            Ok((actions, thought)) => {
                for (i, a) in self.spec.robot_indices().zip(actions) {
                    self.joint[i] = a;
                }
                (Some(thought), None)
            }
            Err(miss) => {
                self.counters.robot_late += 1;
                self.metrics.robot_late.fetch_add(1, Relaxed);
                (None, Some(miss))
            }
        };

        self.kitchen
            .step(&mut self.state, &self.joint, &mut self.info);
        if self.state.timestep < self.spec.horizon {
            self.robots.request(&self.state);
        }
        let n = self.joint.len();
        self.score += self.info.sparse[..n].iter().sum::<f64>();

        self.live.send_modify(|live| {
            live.tick = self.state.timestep;
            live.score = self.score;
            live.state.clone_from(&self.state);
        });
        let state_json = self.kitchen.state_to_json(&self.state);
        let mut frame = String::new();
        let mut msg = StateMsg {
            v: V,
            tick: self.state.timestep,
            server_time: Num(wall),
            state: state_json,
            score: Num(self.score),
            steps_left: self.spec.horizon.saturating_sub(self.state.timestep),
            sparse: nums(&self.info.sparse[..n]),
            events: StateMsg::events_of(&self.info.events[..n]),
            ack_seq: None,
        };
        // Each person's frame acknowledges their own key; the last one open gets the frame itself
        // (one person: no copy).
        let mut open = self.seats.iter().filter(|s| s.conn.is_some()).count();
        for seat in &self.seats {
            let Some((_, tx)) = &seat.conn else {
                continue;
            };
            let ack = keys.iter().find(|k| k.0 == seat.player).map(|k| k.1.seq);
            if ack != msg.ack_seq || frame.is_empty() {
                msg.ack_seq = ack;
                frame = protocol::state_frame(&msg);
            }
            open -= 1;
            let out = if open == 0 {
                std::mem::take(&mut frame)
            } else {
                frame.clone()
            };
            push(&mut self.counters, &self.metrics, tx, Outgoing::State(out));
        }
        let state_json = msg.state;

        let mut extra = serde_json::Map::new();
        extra.insert("wall_ms".into(), json!(round3(wall)));
        extra.insert("late_ms".into(), json!(round3(late.as_secs_f64() * 1000.0)));
        if several {
            if !keys.is_empty() {
                let keys: Vec<_> = keys.into_iter().map(|k| k.1).collect();
                extra.insert("keys".into(), json!(keys));
            }
        } else if let Some((_, k)) = keys.pop() {
            extra.insert("key".into(), json!(k));
        }
        if let Some(thought) = thought {
            extra.insert(
                "think_us".into(),
                json!(thought
                    .think_us
                    .iter()
                    .map(|x| (x * 10.0).round() / 10.0)
                    .collect::<Vec<_>>()),
            );
            if !thought.failures.is_empty() {
                tracing::warn!("robot failures: {:?}", thought.failures);
                extra.insert("robot_failures".into(), json!(thought.failures));
            }
        }
        if let Some(miss) = robot_miss {
            let why = match miss {
                Miss::Late => "late",
                Miss::Failed => "failed",
            };
            extra.insert("robot".into(), json!(why));
        }
        if several {
            if !rtts.is_empty() {
                extra.insert("rtts".into(), json!(rtts));
            }
        } else if let Some(r) = rtts.pop() {
            extra.insert("rtt_ms".into(), json!(r.ms));
        }
        self.log.step(&self.joint, &self.info, state_json, extra)?;
        self.set_status();
        Ok(())
    }

    async fn finish(mut self, reason: EndReason) {
        if let Some(at) = self.counters.paused_at.take() {
            self.counters.paused_ms += at.elapsed().as_secs_f64() * 1000.0;
        }
        let mut extra = json!({
            "game_id": self.id,
            "wall_ms": now_ms(),
            "robot_late": self.counters.robot_late,
            "frames_dropped": self.counters.frames_dropped,
            "disconnects": self.counters.disconnects,
            "paused_ms": round3(self.counters.paused_ms),
        });
        if !self.left.is_empty() {
            extra["left"] = json!(self.left);
        }
        let ending = Ending {
            reason,
            steps: self.steps(),
            score: self.score,
            left: std::mem::take(&mut self.left),
        };
        if let Err(e) = self.log.end(reason, extra) {
            tracing::error!(game = %self.id, "writing the end record failed: {e}");
        }
        self.status.send_replace(Status::Ended(ending.clone()));
        self.metrics.games_ended.fetch_add(1, Relaxed);
        for seat in &mut self.seats {
            if let Some((_, tx)) = seat.conn.take() {
                // Control frames are never dropped: the client gets the end, then the close.
                tx.push(Outgoing::Control(ending.for_player(seat.player).to_frame()));
                tx.push(Outgoing::Close(1000, "game over"));
            }
        }
    }
}

/// Queues `out` for `tx` (a full queue drops a stale state), counting what it dropped.
fn push(counters: &mut Counters, metrics: &Metrics, tx: &outbox::Sender, out: Outgoing) {
    let dropped = tx.push(out);
    if dropped > 0 {
        // The client reads too slowly; a newer state superseded the dropped one.
        counters.frames_dropped += dropped;
        metrics
            .frames_dropped
            .fetch_add(u64::from(dropped), Relaxed);
    }
}

/// Milliseconds to the microsecond, so logs do not carry 17 meaningless digits.
fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}
