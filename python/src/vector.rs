//! `VectorKitchen`: N games of one layout stepped in one call, with the GIL released, writing into
//! numpy arrays this object owns. With `threads > 1` the calling thread and the `threads - 1`
//! workers of the object's own [`Pool`] (which spin between calls) each step a contiguous share of
//! the games; a thread done with its own takes the shares (or their runs) no thread has begun, so a
//! worker that the machine's other work keeps off its core does not hold the call up. Below
//! [`min_games`] games per thread the call stays on the calling thread. Each game is stepped by one thread from its own state, RNGs and
//! partner, so the results do not depend on the thread count or on who stepped which run.
//!
//! In self-play both seats are the caller's (actions `[N, 2]`, observations `[N, 2, ...]`); with a
//! `partner`, a coach agent per game (`bots::build_with`) plays the other seat inside the same call,
//! so the caller gives the learner's actions `[N]` and gets its observations `[N, ...]`. Rewards are
//! the team's sparse reward `[N]`; the per-agent ones are separate arrays.
//!
//! Autoreset follows gymnasium's default next-step rule: the step after a game ends resets it
//! (its actions are ignored, its rewards are 0 and its observation is the start state's).

use crate::obs::{self, Buffer, Encoder, Slice};
use crate::pool::Pool;
use crate::starts::{self, Start};
use crate::{convert, load_kitchen, value_error};
use bots::{Agent, AgentRng};
use encodings::Element;
use kitchen::{Action, Item, Kitchen as Engine, Object, State, StepInfo, Tile};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rand::SeedableRng;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// N kitchens of one layout and their output buffers.
#[pyclass(module = "coach_kitchen._native", name = "VectorKitchen")]
pub struct VectorKitchen {
    engine: Engine,
    states: Vec<State>,
    infos: Vec<StepInfo>,
    /// Whether game `i` ended at the last step (it resets at the next).
    ended: Vec<bool>,
    actions: Vec<Action>,
    horizon: u32,
    encoder: Option<Encoder>,
    obs: Option<Buffer>,
    /// The team's sparse reward per game, `[N]`.
    team: Py<PyArray1<f32>>,
    rewards: Py<PyArray2<f32>>,
    shaped: Py<PyArray2<f32>>,
    events: Py<PyArray2<u32>>,
    /// Per game, how many full pots began cooking at the last step, `[N]` (counted only with
    /// `cook_starts=True`, else zeros).
    cooks: Py<PyArray1<u32>>,
    count_cooks: bool,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    /// One partner agent per game (learner-plus-partner mode), empty in self-play; behind a lock
    /// because agents are `Send` but not `Sync` (only `&mut self` methods touch them).
    agents: Mutex<Vec<Box<dyn Agent>>>,
    /// The partner's name, if any.
    partner: Option<String>,
    /// The learner's seat in learner-plus-partner mode.
    learner: usize,
    /// Each game's partner RNG.
    rngs: Vec<AgentRng>,
    /// Each game's start-state RNG.
    start_rngs: Vec<AgentRng>,
    start: Start,
    /// `threads - 1` workers (the calling thread steps games itself); None for 1 thread.
    pool: Option<Pool>,
    threads: usize,
    /// The fewest games a thread takes: below that, waking a worker costs more than it saves.
    min_games: usize,
}

/// What every run of games shares.
#[derive(Copy, Clone)]
struct Ctx<'a> {
    engine: &'a Engine,
    horizon: u32,
    enc: Option<&'a Encoder>,
    /// The learner's seat when a partner plays the other (then only the learner is encoded).
    learner: Option<usize>,
    start: Start,
    mode: Mode,
    /// Whether to count the full pots that begin cooking (`cook_starts`).
    count_cooks: bool,
}

/// What one call does to the games.
#[derive(Copy, Clone, PartialEq, Eq)]
enum Mode {
    /// Step every game (resetting the ones that ended at the last call).
    Step,
    /// Reset every game.
    ResetAll,
    /// Reset the games that ended at the last call and leave the others as they are.
    ResetEnded,
}

/// The output slices of one contiguous run of games, starting at game `first`.
struct Job<'a, E> {
    first: usize,
    states: &'a mut [State],
    infos: &'a mut [StepInfo],
    ended: &'a mut [bool],
    actions: &'a mut [Action],
    agents: &'a mut [Box<dyn Agent>],
    rngs: &'a mut [AgentRng],
    start_rngs: &'a mut [AgentRng],
    out: Outs<'a>,
    obs: &'a mut [E],
}

/// Splits `s` into pieces of `size * per` elements (the last may be shorter; `per` may be 0).
fn split<T>(mut s: &mut [T], size: usize, per: usize, pieces: usize) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(pieces);
    for _ in 0..pieces {
        let (a, b) = s.split_at_mut((size * per).min(s.len()));
        out.push(a);
        s = b;
    }
    out
}

impl<E: Element> Job<'_, E> {
    /// Steps (or resets, after an end) every game of the run and encodes its observation; the
    /// partner (if any) acts first, on the state before the step.
    fn run(self, cx: Ctx<'_>) -> Result<(), String> {
        let per = self.obs.len() / self.states.len().max(1);
        let games = self.states.iter_mut().zip(self.infos.iter_mut());
        for (i, (state, info)) in games.enumerate() {
            if cx.mode == Mode::ResetEnded && !self.ended[i] {
                continue;
            }
            if cx.mode == Mode::ResetAll || self.ended[i] {
                let rng = &mut self.start_rngs[i];
                starts::reset(cx.engine, state, cx.start, rng);
                *info = StepInfo::default();
                if let Some(c) = self.out.cooks.get_mut(i) {
                    *c = 0;
                }
                self.ended[i] = false;
                self.out.truncated[i] = false;
                if let Some(a) = self.agents.get_mut(i) {
                    a.reset();
                }
            } else {
                if let (Some(me), Some(agent)) = (cx.learner, self.agents.get_mut(i)) {
                    let other = 1 - me;
                    let a = agent.act(cx.engine, state, other, &mut self.rngs[i]);
                    if let Some(why) = agent.take_failure() {
                        return Err(format!("game {}: partner: {why}", self.first + i));
                    }
                    self.actions[2 * i + other] = a;
                }
                let idle = if cx.count_cooks {
                    idle_pots(cx.engine, state)
                } else {
                    0
                };
                cx.engine.step(state, &self.actions[2 * i..2 * i + 2], info);
                if cx.count_cooks {
                    self.out.cooks[i] = cooks_started(cx.engine, state, idle);
                }
                let end = state.timestep >= cx.horizon;
                self.ended[i] = end;
                self.out.truncated[i] = end;
            }
            self.out.terminated[i] = false;
            let both = 2 * i..2 * i + 2;
            for (r, x) in self.out.rewards[both.clone()].iter_mut().zip(&info.sparse) {
                *r = *x as f32;
            }
            self.out.team[i] = (info.sparse[0] + info.sparse[1]) as f32;
            for (r, x) in self.out.shaped[both.clone()].iter_mut().zip(&info.shaped) {
                *r = *x as f32;
            }
            for (e, x) in self.out.events[both].iter_mut().zip(&info.events) {
                *e = x.0;
            }
            if let Some(enc) = cx.enc {
                let out = &mut self.obs[i * per..(i + 1) * per];
                let r = match cx.learner {
                    Some(me) => enc.encode_player(state, me, out),
                    None => enc.encode(state, out),
                };
                r.map_err(|e| format!("game {}: {e}", self.first + i))?;
            }
        }
        Ok(())
    }
}

impl VectorKitchen {
    /// Runs every game once (a step, or a reset of all when `reset`), the GIL released.
    fn advance(&mut self, py: Python<'_>, mode: Mode) -> PyResult<()> {
        let mut team = self.team.bind(py).try_readwrite().map_err(value_error)?;
        let mut rewards = self.rewards.bind(py).try_readwrite().map_err(value_error)?;
        let mut shaped = self.shaped.bind(py).try_readwrite().map_err(value_error)?;
        let mut events = self.events.bind(py).try_readwrite().map_err(value_error)?;
        let mut cooks = self.cooks.bind(py).try_readwrite().map_err(value_error)?;
        let mut term = self
            .terminated
            .bind(py)
            .try_readwrite()
            .map_err(value_error)?;
        let mut trunc = self
            .truncated
            .bind(py)
            .try_readwrite()
            .map_err(value_error)?;
        let outs = Outs {
            team: team.as_slice_mut().map_err(value_error)?,
            rewards: rewards.as_slice_mut().map_err(value_error)?,
            shaped: shaped.as_slice_mut().map_err(value_error)?,
            events: events.as_slice_mut().map_err(value_error)?,
            cooks: cooks.as_slice_mut().map_err(value_error)?,
            terminated: term.as_slice_mut().map_err(value_error)?,
            truncated: trunc.as_slice_mut().map_err(value_error)?,
        };
        // Taken out for the call so that the games can be borrowed mutably beside it.
        let buf = self.obs.take();
        let result = match &buf {
            None => Ok(self.run_all::<u8>(py, outs, &mut [], mode)),
            Some(b) => b.with_slice(py, |s| match s {
                Slice::F32(o) => self.run_all(py, outs, o, mode),
                Slice::U8(o) => self.run_all(py, outs, o, mode),
            }),
        };
        self.obs = buf;
        result?.map_err(value_error)
    }

    fn run_all<E: Element>(
        &mut self,
        py: Python<'_>,
        outs: Outs<'_>,
        obs: &mut [E],
        mode: Mode,
    ) -> Result<(), String> {
        let n = self.states.len();
        let threads = match &self.pool {
            Some(p) => (p.workers() + 1).min(n / self.min_games).max(1),
            None => 1,
        };
        // Each thread's share is contiguous and cut into `RUNS_PER_THREAD` runs that it steps from
        // the front, so a game stays on the same thread (and core) from call to call unless the
        // other thread finishes first and takes runs from the back. One thread takes one run.
        let runs = if threads > 1 { RUNS_PER_THREAD } else { 1 };
        let size = n.div_ceil(threads * runs);
        let pieces = n.div_ceil(size);
        let per = obs.len() / n;
        let agents_vec = self
            .agents
            .get_mut()
            .map_err(|_| "partner: poisoned by an earlier panic".to_string())?;
        let has_agents = !agents_vec.is_empty() as usize;
        let mut states = split(&mut self.states, size, 1, pieces).into_iter();
        let mut infos = split(&mut self.infos, size, 1, pieces).into_iter();
        let mut ended = split(&mut self.ended, size, 1, pieces).into_iter();
        let mut actions = split(&mut self.actions, size, 2, pieces).into_iter();
        let mut agents = split(agents_vec, size, has_agents, pieces).into_iter();
        let mut rngs = split(&mut self.rngs, size, 1, pieces).into_iter();
        let mut start_rngs = split(&mut self.start_rngs, size, 1, pieces).into_iter();
        let mut team = split(outs.team, size, 1, pieces).into_iter();
        let mut rewards = split(outs.rewards, size, 2, pieces).into_iter();
        let mut shaped = split(outs.shaped, size, 2, pieces).into_iter();
        let mut events = split(outs.events, size, 2, pieces).into_iter();
        let mut cooks = split(outs.cooks, size, 1, pieces).into_iter();
        let mut term = split(outs.terminated, size, 1, pieces).into_iter();
        let mut trunc = split(outs.truncated, size, 1, pieces).into_iter();
        let mut obs = split(obs, size, per, pieces).into_iter();
        let mut jobs = Vec::with_capacity(pieces);
        for k in 0..pieces {
            jobs.push(Job {
                first: k * size,
                states: states.next().unwrap_or_default(),
                infos: infos.next().unwrap_or_default(),
                ended: ended.next().unwrap_or_default(),
                actions: actions.next().unwrap_or_default(),
                agents: agents.next().unwrap_or_default(),
                rngs: rngs.next().unwrap_or_default(),
                start_rngs: start_rngs.next().unwrap_or_default(),
                out: Outs {
                    team: team.next().unwrap_or_default(),
                    rewards: rewards.next().unwrap_or_default(),
                    shaped: shaped.next().unwrap_or_default(),
                    events: events.next().unwrap_or_default(),
                    cooks: cooks.next().unwrap_or_default(),
                    terminated: term.next().unwrap_or_default(),
                    truncated: trunc.next().unwrap_or_default(),
                },
                obs: obs.next().unwrap_or_default(),
            });
        }
        let cx = Ctx {
            engine: &self.engine,
            horizon: self.horizon,
            enc: self.encoder.as_ref(),
            learner: self.partner.as_ref().map(|_| self.learner),
            start: self.start,
            mode,
            count_cooks: self.count_cooks,
        };
        let pool = self.pool.as_ref().filter(|_| jobs.len() > 1);
        py.allow_threads(move || {
            let Some(pool) = pool else {
                return jobs.into_iter().try_for_each(|j| j.run(cx));
            };
            let shares: Vec<Share> = (0..threads)
                .map(|t| Share::new(t * pieces / threads, (t + 1) * pieces / threads))
                .collect();
            let jobs: Vec<Mutex<Option<Job<'_, E>>>> =
                jobs.into_iter().map(|j| Mutex::new(Some(j))).collect();
            // The failure of the lowest-numbered game, as one thread would have reported it.
            let failure: Mutex<Option<(usize, String)>> = Mutex::new(None);
            let run = |k: usize| {
                let job = jobs[k].lock().ok().and_then(|mut j| j.take());
                if let Some(job) = job {
                    let first = job.first;
                    if let Err(e) = job.run(cx) {
                        let mut f = failure.lock().unwrap_or_else(|e| e.into_inner());
                        if f.as_ref().is_none_or(|(g, _)| first < *g) {
                            *f = Some((first, e));
                        }
                    }
                }
            };
            pool.run(threads, &|t| {
                while let Some(k) = shares[t].take_front() {
                    run(k);
                }
                for other in (1..threads).map(|d| (t + d) % threads) {
                    while let Some(k) = shares[other].take_back() {
                        run(k);
                    }
                }
            });
            match failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
                Some((_, e)) => Err(e),
                None => Ok(()),
            }
        })
    }

    fn returns(&self, py: Python<'_>) -> (PyObject, PyObject, PyObject, PyObject) {
        (
            self.observation(py),
            self.team.clone_ref(py).into_any(),
            self.terminated.clone_ref(py).into_any(),
            self.truncated.clone_ref(py).into_any(),
        )
    }

    fn observation(&self, py: Python<'_>) -> PyObject {
        self.obs
            .as_ref()
            .map_or_else(|| py.None(), |b| b.object(py))
    }

    fn index(&self, i: usize) -> PyResult<usize> {
        if i < self.states.len() {
            Ok(i)
        } else {
            Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "env index {i} out of range for {} envs",
                self.states.len()
            )))
        }
    }

    /// Reseeds game `i`'s partner and start RNGs from `seed`.
    fn seed_game(&mut self, i: usize, seed: u64) {
        self.rngs[i] = AgentRng::seed_from_u64(seed);
        let mut s = AgentRng::seed_from_u64(seed);
        s.set_stream(1);
        self.start_rngs[i] = s;
    }
}

/// The fewest games worth handing to one more thread with `enc`: a game takes ~0.03-0.06 us to
/// step, ~0.1 us with a greedy partner or the lossless encoding and ~1 us featurized. A spinning
/// [`Pool`] worker takes a task up in about a microsecond, but on a loaded machine a second thread
/// lost to one below these sizes (kept from the rayon pool's, which paid ~100 us a wake), and they
/// are what was measured to pay on an idle one.
fn min_games(enc: Option<&Encoder>, partner: bool) -> usize {
    match (enc, partner) {
        (None, false) => 4096,
        (None, true) | (Some(Encoder::Lossless(_)), _) => 512,
        (Some(Encoder::Featurized(_)), _) => 128,
    }
}

/// How many runs each thread's share of a call is cut into (see `run_all`); the others take a
/// share's runs only when its thread has not begun them by the time they are done. One run per
/// thread was 10-15% faster at 4096 games on 2 threads while every greedy kept 32 KB of tables of
/// its own (a stolen run's memory moved between the cores); with the tables shared per terrain,
/// 8 runs were as fast in a balanced call (learner + greedy at 4096 games on 2 threads: a median
/// 25.7-27.9x the Python loop against 26.3-29.7x) and let one core take over from a descheduled one.
const RUNS_PER_THREAD: usize = 8;

/// One thread's share of a call's runs, `[front, back)`: its owner takes them from the front, the
/// other threads, once done with theirs, from the back.
#[repr(align(128))]
struct Share(AtomicU64);

impl Share {
    fn new(front: usize, back: usize) -> Share {
        Share(AtomicU64::new(((front as u64) << 32) | back as u64))
    }

    /// Takes the first run left, if any.
    fn take_front(&self) -> Option<usize> {
        self.take(true)
    }

    /// Takes the last run left, if any.
    fn take_back(&self) -> Option<usize> {
        self.take(false)
    }

    fn take(&self, front: bool) -> Option<usize> {
        let mut cur = self.0.load(Ordering::Acquire);
        loop {
            let (lo, hi) = (cur >> 32, cur & 0xffff_ffff);
            if lo >= hi {
                return None;
            }
            let (next, got) = if front {
                (((lo + 1) << 32) | hi, lo)
            } else {
                ((lo << 32) | (hi - 1), hi - 1)
            };
            match self
                .0
                .compare_exchange_weak(cur, next, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return Some(got as usize),
                Err(now) => cur = now,
            }
        }
    }
}

/// The per-game output slices of one call (or of one job's run of games).
struct Outs<'a> {
    team: &'a mut [f32],
    rewards: &'a mut [f32],
    shaped: &'a mut [f32],
    events: &'a mut [u32],
    cooks: &'a mut [u32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
}

/// A bitset of the pots (by index in the layout's pot list, at most 32) that are not cooking:
/// empty, or holding a soup that has not begun.
fn idle_pots(engine: &Engine, state: &State) -> u32 {
    let mut bits = 0;
    for (k, &pot) in engine.positions(Tile::Pot).iter().enumerate().take(32) {
        let idle = match state.object_at(pot) {
            Some(Object {
                item: Item::Soup(s),
                ..
            }) => s.is_idle(),
            _ => true,
        };
        if idle {
            bits |= 1 << k;
        }
    }
    bits
}

/// How many of the pots in `before` (an [`idle_pots`] bitset) now hold a full soup that is cooking
/// (or done): the kitchen began cooking a full pot at this step (under the new dynamics when a
/// chef pressed interact at it, under the old when its last ingredient went in).
fn cooks_started(engine: &Engine, state: &State, before: u32) -> u32 {
    let mut n = 0;
    for (k, &pot) in engine.positions(Tile::Pot).iter().enumerate().take(32) {
        if before >> k & 1 == 0 {
            continue;
        }
        if let Some(Object {
            item: Item::Soup(s),
            ..
        }) = state.object_at(pot)
        {
            n += u32::from(!s.is_idle() && s.len as usize >= engine.max_ingredients());
        }
    }
    n
}

#[pymethods]
impl VectorKitchen {
    /// `num_envs` kitchens of `layout`; `encoding` is None, "lossless" or "featurized"; `threads`
    /// is the size of the pool that steps them (1: the calling thread only); `partner` (a coach
    /// agent name) plays the seat that is not `learner` in every game; `start` is "fixed",
    /// "random" or "random_objects[:P]"; `cook_starts` counts the full pots that begin cooking at
    /// each step (`cook_starts`).
    #[new]
    #[pyo3(signature = (layout, num_envs, encoding=None, horizon=400, threads=1, old_dynamics=None, dtype=None, num_pots=2, partner=None, learner=0, start="fixed", cook_starts=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        layout: &str,
        num_envs: usize,
        encoding: Option<&str>,
        horizon: u32,
        threads: usize,
        old_dynamics: Option<bool>,
        dtype: Option<&Bound<'_, PyAny>>,
        num_pots: usize,
        partner: Option<&str>,
        learner: usize,
        start: &str,
        cook_starts: bool,
    ) -> PyResult<VectorKitchen> {
        if num_envs == 0 {
            return Err(value_error("num_envs: must be at least 1"));
        }
        if num_envs > 1 << 24 {
            return Err(value_error(format!(
                "num_envs: {num_envs} is more than 2^24"
            )));
        }
        if threads == 0 {
            return Err(value_error("threads: must be at least 1"));
        }
        if horizon == 0 {
            return Err(value_error("horizon: must be at least 1"));
        }
        if learner > 1 {
            return Err(value_error(format!(
                "learner: seat {learner} (expected 0 or 1)"
            )));
        }
        let start = Start::parse(start).map_err(value_error)?;
        let engine = load_kitchen(layout, old_dynamics)?;
        if engine.num_players() != 2 {
            return Err(value_error(format!(
                "layout {layout}: {} players (VectorKitchen needs 2)",
                engine.num_players()
            )));
        }
        let seats = if partner.is_some() { 1 } else { 2 };
        let (encoder, obs) = match encoding {
            None => {
                if dtype.is_some() {
                    return Err(value_error("dtype: given without an encoding"));
                }
                (None, None)
            }
            Some(name) => {
                let enc = Encoder::new(name, &engine, horizon, num_pots)?;
                let dt = obs::dtype(dtype, name)?;
                let mut shape = vec![num_envs];
                if seats == 2 {
                    shape.push(2);
                }
                shape.extend(enc.player_shape());
                let buf = Buffer::zeros(py, dt, &shape);
                (Some(enc), Some(buf))
            }
        };
        let agents = match partner {
            None => Vec::new(),
            Some(name) => {
                // One agent per game; greedy ones share the process's planner for the layout, an
                // onnx: file is parsed once.
                bots::build_many(name, &engine, horizon, crate::agents::files(), num_envs)
                    .map_err(|e| value_error(format!("partner {name:?}: {e}")))?
            }
        };
        let pool = if threads > 1 {
            Some(Pool::new(threads - 1).map_err(|e| value_error(format!("threads: {e}")))?)
        } else {
            None
        };
        let min_games = min_games(encoder.as_ref(), partner.is_some());
        let start_state = engine.start_state();
        let mut v = VectorKitchen {
            states: vec![start_state; num_envs],
            infos: vec![StepInfo::default(); num_envs],
            ended: vec![false; num_envs],
            actions: vec![Action::Stay; 2 * num_envs],
            horizon,
            encoder,
            obs,
            team: PyArray1::zeros(py, [num_envs], false).unbind(),
            rewards: PyArray2::zeros(py, [num_envs, 2], false).unbind(),
            shaped: PyArray2::zeros(py, [num_envs, 2], false).unbind(),
            events: PyArray2::zeros(py, [num_envs, 2], false).unbind(),
            cooks: PyArray1::zeros(py, [num_envs], false).unbind(),
            count_cooks: cook_starts,
            terminated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            agents: Mutex::new(agents),
            partner: partner.map(str::to_string),
            learner,
            rngs: Vec::with_capacity(num_envs),
            start_rngs: Vec::with_capacity(num_envs),
            start,
            pool,
            threads,
            min_games,
            engine,
        };
        for i in 0..num_envs {
            v.rngs.push(AgentRng::seed_from_u64(i as u64));
            v.start_rngs.push(AgentRng::seed_from_u64(i as u64));
            v.seed_game(i, i as u64);
        }
        for s in &mut v.states {
            v.engine.reserve(s);
        }
        Ok(v)
    }

    /// Resets every game (to the start state, or a random one with `start="random"`); `seeds`
    /// (one per game) reseed each game's partner and start RNGs. Returns the observations (None
    /// without an encoding).
    #[pyo3(signature = (seeds=None))]
    fn reset(&mut self, py: Python<'_>, seeds: Option<Vec<u64>>) -> PyResult<PyObject> {
        if let Some(seeds) = seeds {
            if seeds.len() != self.states.len() {
                return Err(value_error(format!(
                    "seeds: {} seeds for {} envs",
                    seeds.len(),
                    self.states.len()
                )));
            }
            for (i, s) in seeds.into_iter().enumerate() {
                self.seed_game(i, s);
            }
        }
        self.advance(py, Mode::ResetAll)?;
        Ok(self.observation(py))
    }

    /// Resets only the games that ended at the last step (same-step autoreset, as SB3's `VecEnv`
    /// does); their rewards become 0 and their observations the new start's. Returns the
    /// observations.
    fn reset_ended(&mut self, py: Python<'_>) -> PyResult<PyObject> {
        self.advance(py, Mode::ResetEnded)?;
        Ok(self.observation(py))
    }

    /// Steps every game by `actions`: `[N, 2]` int64 action indices in self-play, `[N]` (the
    /// learner's) with a partner. Returns `(observations, team sparse rewards [N], terminated [N],
    /// truncated [N])`, the arrays this object owns (overwritten by the next call).
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArrayDyn<'_, i64>,
    ) -> PyResult<(PyObject, PyObject, PyObject, PyObject)> {
        let n = self.states.len();
        let view = actions.as_array();
        if self.partner.is_some() {
            if actions.shape() != [n] {
                return Err(value_error(format!(
                    "actions: shape {:?}, expected [{n}] (num_envs; the partner plays the other seat)",
                    actions.shape()
                )));
            }
            let me = self.learner;
            let set = |slot: &mut Action, i: usize, a: i64| -> PyResult<()> {
                *slot = match usize::try_from(a).ok().and_then(Action::from_index) {
                    Some(x) => x,
                    None => convert::action_index(a, &format!("actions[{i}]"))?,
                };
                Ok(())
            };
            let slots = self.actions.iter_mut().skip(me).step_by(2);
            match actions.as_slice() {
                // A contiguous array (the usual case) is read without ndarray's iterator.
                Ok(s) => {
                    for (i, (slot, &a)) in slots.zip(s).enumerate() {
                        set(slot, i, a)?;
                    }
                }
                Err(_) => {
                    for (i, (slot, &a)) in slots.zip(view.iter()).enumerate() {
                        set(slot, i, a)?;
                    }
                }
            }
        } else {
            if actions.shape() != [n, 2] {
                return Err(value_error(format!(
                    "actions: shape {:?}, expected [{n}, 2] (num_envs, players)",
                    actions.shape()
                )));
            }
            // Row-major, like `self.actions`; the name of a bad entry is formatted only on error.
            let set = |slot: &mut Action, k: usize, a: i64| -> PyResult<()> {
                *slot = match usize::try_from(a).ok().and_then(Action::from_index) {
                    Some(x) => x,
                    None => convert::action_index(a, &format!("actions[{}, {}]", k / 2, k % 2))?,
                };
                Ok(())
            };
            match actions.as_slice() {
                Ok(s) => {
                    for (k, (slot, &a)) in self.actions.iter_mut().zip(s).enumerate() {
                        set(slot, k, a)?;
                    }
                }
                Err(_) => {
                    for (k, (slot, &a)) in self.actions.iter_mut().zip(view.iter()).enumerate() {
                        set(slot, k, a)?;
                    }
                }
            }
        }
        self.advance(py, Mode::Step)?;
        Ok(self.returns(py))
    }

    /// The partner's agent name (None in self-play).
    #[getter]
    fn partner(&self) -> Option<String> {
        self.partner.clone()
    }

    /// The learner's seat (with a partner).
    #[getter]
    fn learner(&self) -> usize {
        self.learner
    }

    /// Per-agent sparse rewards of the last call, `[N, 2]` float32.
    #[getter]
    fn sparse_rewards(&self, py: Python<'_>) -> PyObject {
        self.rewards.clone_ref(py).into_any()
    }

    /// A finite bound on every observation value's magnitude (the largest of the grid's sides,
    /// the longest cook time and the most ingredients a pot takes).
    #[getter]
    fn obs_bound(&self) -> f32 {
        crate::obs::bound(&self.engine)
    }

    /// Number of games.
    #[getter]
    fn num_envs(&self) -> usize {
        self.states.len()
    }

    /// Threads in the pool that steps the games.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// The episode length (games are truncated when their timestep reaches it).
    #[getter]
    fn horizon(&self) -> u32 {
        self.horizon
    }

    /// One player's observation shape (None without an encoding).
    #[getter]
    fn player_shape(&self) -> Option<Vec<usize>> {
        self.encoder.as_ref().map(Encoder::player_shape)
    }

    /// The observation buffer: `[N, 2, ...]` in self-play, `[N, ...]` with a partner (None without
    /// an encoding).
    #[getter]
    fn observations(&self, py: Python<'_>) -> PyObject {
        self.observation(py)
    }

    /// Shaped rewards of the last call, `[N, 2]` float32.
    #[getter]
    fn shaped_rewards(&self, py: Python<'_>) -> PyObject {
        self.shaped.clone_ref(py).into_any()
    }

    /// Events of the last call, `[N, 2]` uint32 bitsets (bit k is `EVENT_NAMES[k]`).
    #[getter]
    fn events(&self, py: Python<'_>) -> PyObject {
        self.events.clone_ref(py).into_any()
    }

    /// Per game, how many full pots began cooking at the last step, `[N]` uint32 (zeros unless
    /// built with `cook_starts=True`). No reference event says so; shaping may reward it.
    #[getter]
    fn cook_starts(&self, py: Python<'_>) -> PyObject {
        self.cooks.clone_ref(py).into_any()
    }

    /// Timesteps of every game.
    #[getter]
    fn timesteps(&self) -> Vec<u32> {
        self.states.iter().map(|s| s.timestep).collect()
    }

    /// Game `i`'s state in `to_dict` form.
    fn state(&self, py: Python<'_>, i: usize) -> PyResult<PyObject> {
        let i = self.index(i)?;
        convert::from_json(py, &self.engine.state_to_json(&self.states[i]))
    }

    /// Replaces game `i`'s state with a `to_dict` dict (checked first; its observation is not
    /// rewritten until the next step).
    fn set_state(&mut self, i: usize, state: &Bound<'_, PyAny>) -> PyResult<()> {
        let i = self.index(i)?;
        self.states[i] = convert::state(&self.engine, state)?;
        self.ended[i] = false;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_hand_out_every_run_once_to_owners_and_thieves() {
        for (front, back) in [(0, 0), (3, 4), (0, 37), (5, 100)] {
            let share = Share::new(front, back);
            let taken: Vec<Mutex<Vec<usize>>> = (0..3).map(|_| Mutex::new(Vec::new())).collect();
            std::thread::scope(|s| {
                for (t, mine) in taken.iter().enumerate() {
                    let share = &share;
                    s.spawn(move || loop {
                        let got = if t == 0 {
                            share.take_front()
                        } else {
                            share.take_back()
                        };
                        match got {
                            Some(k) => mine.lock().unwrap().push(k),
                            None => break,
                        }
                    });
                }
            });
            let lists: Vec<Vec<usize>> =
                taken.into_iter().map(|m| m.into_inner().unwrap()).collect();
            // The owner takes from the front in order, the thieves from the back in order.
            assert!(lists[0].windows(2).all(|w| w[0] < w[1]));
            assert!(lists[1].windows(2).all(|w| w[0] > w[1]));
            let mut all: Vec<usize> = lists.concat();
            all.sort_unstable();
            assert_eq!(all, (front..back).collect::<Vec<_>>());
            assert_eq!(share.take_front(), None);
            assert_eq!(share.take_back(), None);
        }
    }
}
