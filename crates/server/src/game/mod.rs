//! One game: its own tokio task, ticking at a fixed period, authoritative over the state.
//!
//! The task owns the state, the robots and the log. Connections talk to it through a [`GameHandle`]:
//! each person's latest key goes into their own one-slot [`Mailbox`] (the newest key overwrites an
//! unread one, so keys cannot pile up), control events (attach, detach, start) through a small
//! channel. A game may have several people ([`GameSpec::humans`]): it starts when all of them have
//! sent `start`, pauses while any of them is away, and ends when one stays away past the grace (the
//! end names who left; the others are told `partner_left`).
//!
//! Ticks come from `tokio::time::interval` with `MissedTickBehavior::Skip`: a late tick still advances
//! exactly one step, and the schedule stays anchored to its start, so a game of `horizon` steps lasts
//! `horizon` ticks of play however the ticks were served.
//!
//! The task's loop is one `select!` over, in this order: the shutdown signal, the control channel, the
//! tick, the reconnect grace and the start deadline. It is `biased` (polled in that order, not at
//! random) because the order decides what happens when several are ready at once, and that must not
//! be a coin toss: a stopping server ends the game with `shutdown` rather than playing one more step;
//! a detach that arrived before the tick pauses the game before a step is played without that person,
//! and an attach or `start` that arrived counts before the step; a person who is back when their grace
//! runs out has reconnected, not left. A fair, random order would make the same events give different
//! logs.
//!
//! Files, one concept each:
//! - `mod.rs`: the game's public types ([`Status`], [`Ending`], [`LiveState`], [`GameEnv`]) and
//!   [`spawn_game`];
//! - [`handle`]: [`GameHandle`] and the [`Control`] events, how connections reach the game;
//! - [`mailbox`]: the key [`Mailbox`], each person's latest key and round-trip times;
//! - [`presence`]: each person's [`Presence`] and what attach, detach and start do (pause, resume);
//! - [`run`]: the task's biased loop and the end;
//! - [`tick`]: one step: inputs, robots, the kitchen, then the frames and the log line;
//! - [`fanout`]: the frames to every open socket.

mod fanout;
mod handle;
mod mailbox;
mod presence;
mod run;
mod tick;

pub(crate) use handle::Control;
pub use handle::GameHandle;
pub(crate) use mailbox::{Key, Mailbox};
use presence::Presence;

use crate::logfile::GameLog;
use crate::metrics::Metrics;
use crate::protocol::{self, EndMsg, ServerMsg, V};
use crate::robot::Robots;
use crate::spec::GameSpec;
use bots::AgentRng;
use kitchen::{Action, Kitchen, State, StepInfo};
use rand::SeedableRng;
use sessionlog::{EndReason, Num, StepExtra};
use std::sync::atomic::Ordering::Relaxed;
use std::sync::Arc;
use tokio::sync::{mpsc, watch};
use tokio::time::Instant;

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
    let cheap = Robots::cheap(&agents);
    let mut robots = Robots::new(
        Arc::clone(&kitchen),
        agents,
        AgentRng::seed_from_u64(seed),
        cheap,
    );
    robots.request(&state);
    let (ctrl_tx, ctrl_rx) = mpsc::channel(16);
    let (status_tx, status_rx) = watch::channel(Status::Waiting);
    let (live_tx, live_rx) = watch::channel(LiveState {
        tick: state.timestep,
        score: 0.0,
        state: state.clone(),
    });
    let n = kitchen.num_players();
    let mailboxes: Arc<[Mailbox]> = (0..n).map(|_| Mailbox::default()).collect();
    let people = spec.humans.iter().map(|&p| Presence::new(p)).collect();
    let game = Game {
        id: id.clone(),
        layout: protocol::LayoutMsg::of(kitchen.layout()),
        kitchen,
        state,
        info: StepInfo::default(),
        joint: vec![Action::Stay; n],
        log,
        robots,
        mailboxes: Arc::clone(&mailboxes),
        people,
        extra: StepExtra::default(),
        acks: Vec::new(),
        rtt_scratch: Vec::new(),
        frame_buf: Vec::new(),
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
        mailboxes,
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

/// The game task's state: everything one game owns.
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
    mailboxes: Arc<[Mailbox]>,
    /// The people, in player order.
    people: Vec<Presence>,
    /// The step's log `extra`, refilled every tick.
    extra: StepExtra,
    /// This tick's applied key per person (player, seq), for each one's frame `ack_seq`.
    acks: Vec<(usize, u64)>,
    /// A person's round-trip times, moved out of their mailbox.
    rtt_scratch: Vec<f64>,
    /// The state frame being written, reused so a tick's frame grows no buffer once warm.
    frame_buf: Vec<u8>,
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

/// Milliseconds to the microsecond, so logs do not carry 17 meaningless digits.
fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}
