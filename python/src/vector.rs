//! `VectorKitchen`: N games of one layout stepped in one call, with the GIL released, writing into
//! numpy arrays this object owns. The games are split into one contiguous run per thread: the calling
//! thread steps the first run and a rayon pool of `threads - 1` workers the others; below
//! [`min_games`] games per thread the call stays on the calling thread (waking a worker costs more).
//!
//! Autoreset follows gymnasium's default next-step rule: the step after a game ends resets it
//! (its actions are ignored, its rewards are 0 and its observation is the start state's).

use crate::obs::{self, Buffer, Encoder, Slice};
use crate::{convert, load_kitchen, value_error};
use encodings::{Element, EncodeError};
use kitchen::{Action, Kitchen as Engine, State, StepInfo};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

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
    rewards: Py<PyArray2<f32>>,
    shaped: Py<PyArray2<f32>>,
    events: Py<PyArray2<u32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    /// `threads - 1` workers (the calling thread steps one run of games itself); None for 1 thread.
    pool: Option<rayon::ThreadPool>,
    threads: usize,
    /// The fewest games a thread takes: below that, waking a worker costs more than it saves.
    min_games: usize,
}

/// The output slices of one contiguous run of games.
struct Job<'a, E> {
    states: &'a mut [State],
    infos: &'a mut [StepInfo],
    ended: &'a mut [bool],
    actions: &'a [Action],
    rewards: &'a mut [f32],
    shaped: &'a mut [f32],
    events: &'a mut [u32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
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
    /// Steps (or resets, after an end) every game of the run and encodes its observation.
    fn run(
        self,
        engine: &Engine,
        horizon: u32,
        enc: Option<&Encoder>,
        reset: bool,
    ) -> Result<(), EncodeError> {
        let per = self.obs.len() / self.states.len().max(1);
        let games = self.states.iter_mut().zip(self.infos.iter_mut());
        for (i, (state, info)) in games.enumerate() {
            if reset || self.ended[i] {
                engine.reset(state);
                *info = StepInfo::default();
                self.ended[i] = false;
                self.truncated[i] = false;
            } else {
                engine.step(state, &self.actions[2 * i..2 * i + 2], info);
                let end = state.timestep >= horizon;
                self.ended[i] = end;
                self.truncated[i] = end;
            }
            self.terminated[i] = false;
            let both = 2 * i..2 * i + 2;
            for (r, x) in self.rewards[both.clone()].iter_mut().zip(&info.sparse) {
                *r = *x as f32;
            }
            for (r, x) in self.shaped[both.clone()].iter_mut().zip(&info.shaped) {
                *r = *x as f32;
            }
            for (e, x) in self.events[both].iter_mut().zip(&info.events) {
                *e = x.0;
            }
            if let Some(enc) = enc {
                enc.encode(state, &mut self.obs[i * per..(i + 1) * per])?;
            }
        }
        Ok(())
    }
}

impl VectorKitchen {
    /// Runs every game once (a step, or a reset of all when `reset`), the GIL released.
    fn advance(&mut self, py: Python<'_>, reset: bool) -> PyResult<()> {
        let mut rewards = self.rewards.bind(py).try_readwrite().map_err(value_error)?;
        let mut shaped = self.shaped.bind(py).try_readwrite().map_err(value_error)?;
        let mut events = self.events.bind(py).try_readwrite().map_err(value_error)?;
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
            rewards: rewards.as_slice_mut().map_err(value_error)?,
            shaped: shaped.as_slice_mut().map_err(value_error)?,
            events: events.as_slice_mut().map_err(value_error)?,
            terminated: term.as_slice_mut().map_err(value_error)?,
            truncated: trunc.as_slice_mut().map_err(value_error)?,
        };
        // Taken out for the call so that the games can be borrowed mutably beside it.
        let buf = self.obs.take();
        let result = match &buf {
            None => Ok(self.run_all::<u8>(py, outs, &mut [], reset)),
            Some(b) => b.with_slice(py, |s| match s {
                Slice::F32(o) => self.run_all(py, outs, o, reset),
                Slice::U8(o) => self.run_all(py, outs, o, reset),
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
        reset: bool,
    ) -> Result<(), EncodeError> {
        let n = self.states.len();
        let pieces = self.threads.min(n / self.min_games).max(1);
        let size = n.div_ceil(pieces);
        let per = obs.len() / n;
        let mut states = split(&mut self.states, size, 1, pieces).into_iter();
        let mut infos = split(&mut self.infos, size, 1, pieces).into_iter();
        let mut ended = split(&mut self.ended, size, 1, pieces).into_iter();
        let mut rewards = split(outs.rewards, size, 2, pieces).into_iter();
        let mut shaped = split(outs.shaped, size, 2, pieces).into_iter();
        let mut events = split(outs.events, size, 2, pieces).into_iter();
        let mut term = split(outs.terminated, size, 1, pieces).into_iter();
        let mut trunc = split(outs.truncated, size, 1, pieces).into_iter();
        let mut obs = split(obs, size, per, pieces).into_iter();
        let mut jobs = Vec::with_capacity(pieces);
        for actions in self.actions.chunks(2 * size).take(pieces) {
            jobs.push(Job {
                states: states.next().unwrap_or_default(),
                infos: infos.next().unwrap_or_default(),
                ended: ended.next().unwrap_or_default(),
                actions,
                rewards: rewards.next().unwrap_or_default(),
                shaped: shaped.next().unwrap_or_default(),
                events: events.next().unwrap_or_default(),
                terminated: term.next().unwrap_or_default(),
                truncated: trunc.next().unwrap_or_default(),
                obs: obs.next().unwrap_or_default(),
            });
        }
        let engine = &self.engine;
        let horizon = self.horizon;
        let enc = self.encoder.as_ref();
        let pool = self.pool.as_ref().filter(|_| jobs.len() > 1);
        py.allow_threads(move || {
            let rest = jobs.split_off(1);
            let Some(first) = jobs.pop() else {
                return Ok(());
            };
            let Some(pool) = pool else {
                return first.run(engine, horizon, enc, reset);
            };
            // The calling thread runs the first run itself while the pool's workers take the rest.
            let mut results: Vec<Result<(), EncodeError>> = rest.iter().map(|_| Ok(())).collect();
            pool.in_place_scope(|s| {
                for (job, out) in rest.into_iter().zip(results.iter_mut()) {
                    s.spawn(move |_| *out = job.run(engine, horizon, enc, reset));
                }
                first.run(engine, horizon, enc, reset)
            })?;
            results.into_iter().collect()
        })
    }

    fn returns(&self, py: Python<'_>) -> (PyObject, PyObject, PyObject, PyObject) {
        (
            self.observation(py),
            self.rewards.clone_ref(py).into_any(),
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
}

/// The fewest games worth handing to one more thread with `enc`: waking a pool worker took ~100 us
/// on the 2-core VM this was measured on, and a game takes ~0.06 us to step, ~0.14 us with the
/// lossless encoding and ~1 us featurized, so a thread's run must take a few hundred us to pay.
fn min_games(enc: Option<&Encoder>) -> usize {
    match enc {
        None => 4096,
        Some(Encoder::Lossless(_)) => 512,
        Some(Encoder::Featurized(_)) => 128,
    }
}

/// The per-game output slices of one call.
struct Outs<'a> {
    rewards: &'a mut [f32],
    shaped: &'a mut [f32],
    events: &'a mut [u32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
}

#[pymethods]
impl VectorKitchen {
    /// `num_envs` kitchens of `layout`; `encoding` is None, "lossless" or "featurized"; `threads`
    /// is the size of the pool that steps them (1: the calling thread only).
    #[new]
    #[pyo3(signature = (layout, num_envs, encoding=None, horizon=400, threads=1, old_dynamics=None, dtype=None, num_pots=2))]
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
        let engine = load_kitchen(layout, old_dynamics)?;
        if engine.num_players() != 2 {
            return Err(value_error(format!(
                "layout {layout}: {} players (VectorKitchen needs 2)",
                engine.num_players()
            )));
        }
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
                let mut shape = vec![num_envs, 2];
                shape.extend(enc.player_shape());
                let buf = Buffer::zeros(py, dt, &shape);
                (Some(enc), Some(buf))
            }
        };
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .build()
                    .map_err(value_error)?,
            )
        } else {
            None
        };
        let min_games = min_games(encoder.as_ref());
        let start = engine.start_state();
        let mut v = VectorKitchen {
            states: vec![start; num_envs],
            infos: vec![StepInfo::default(); num_envs],
            ended: vec![false; num_envs],
            actions: vec![Action::Stay; 2 * num_envs],
            horizon,
            encoder,
            obs,
            rewards: PyArray2::zeros(py, [num_envs, 2], false).unbind(),
            shaped: PyArray2::zeros(py, [num_envs, 2], false).unbind(),
            events: PyArray2::zeros(py, [num_envs, 2], false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            pool,
            threads,
            min_games,
            engine,
        };
        for s in &mut v.states {
            v.engine.reserve(s);
        }
        Ok(v)
    }

    /// Resets every game to the start state; returns the observations (None without an encoding).
    fn reset(&mut self, py: Python<'_>) -> PyResult<PyObject> {
        self.advance(py, true)?;
        Ok(self.observation(py))
    }

    /// Steps every game by `actions` (`[N, 2]` int64 action indices); returns
    /// `(observations, sparse rewards [N, 2], terminated [N], truncated [N])`, the arrays this object
    /// owns (overwritten by the next call).
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, i64>,
    ) -> PyResult<(PyObject, PyObject, PyObject, PyObject)> {
        let n = self.states.len();
        if actions.shape() != [n, 2] {
            return Err(value_error(format!(
                "actions: shape {:?}, expected [{n}, 2] (num_envs, players)",
                actions.shape()
            )));
        }
        // Row-major, like `self.actions`; the name of a bad entry is formatted only on error.
        for (k, (slot, &a)) in self.actions.iter_mut().zip(actions.as_array()).enumerate() {
            *slot = match usize::try_from(a).ok().and_then(Action::from_index) {
                Some(x) => x,
                None => convert::action_index(a, &format!("actions[{}, {}]", k / 2, k % 2))?,
            };
        }
        self.advance(py, false)?;
        Ok(self.returns(py))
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

    /// The observation buffer `[N, 2, ...]` (None without an encoding).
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
