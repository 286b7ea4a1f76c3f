//! `Kitchen`: one game stepped from Python, with states in the reference's `to_dict` form.

use crate::convert::{self, from_json};
use crate::obs::{Buffer, Dtype, Encoder};
use crate::starts::{self, Start};
use crate::{load_kitchen, value_error};
use bots::AgentRng;
use kitchen::{Kitchen as Engine, State, StepInfo};
use pyo3::prelude::*;
use pyo3::types::PyList;
use rand::SeedableRng;

/// One kitchen: a layout, its current state, and the last step's rewards and events.
#[pyclass(module = "coach_kitchen._native", name = "Kitchen")]
pub struct Kitchen {
    pub(crate) engine: Engine,
    pub(crate) state: State,
    info: StepInfo,
    horizon: u32,
    seed: Option<u64>,
    start: Start,
    rng: AgentRng,
    lossless: Option<Encoder>,
    featurizer: Option<Encoder>,
}

/// The events of each of `n` agents as lists of names.
pub(crate) fn events_to_py(py: Python<'_>, info: &StepInfo, n: usize) -> PyResult<PyObject> {
    let per: Vec<Vec<&'static str>> = info.events[..n]
        .iter()
        .map(|set| set.iter().map(|e| e.name()).collect())
        .collect();
    Ok(PyList::new(py, per)?.into_any().unbind())
}

#[pymethods]
impl Kitchen {
    /// A kitchen for a layout name or path; `old_dynamics` overrides the layout's own setting;
    /// `start="random"` makes `reset` put the players on random floor cells (seeded by `reset`).
    #[new]
    #[pyo3(signature = (layout, old_dynamics=None, horizon=400, start="fixed"))]
    fn new(
        layout: &str,
        old_dynamics: Option<bool>,
        horizon: u32,
        start: &str,
    ) -> PyResult<Kitchen> {
        let start = Start::parse(start).map_err(value_error)?;
        let engine = load_kitchen(layout, old_dynamics)?;
        let state = engine.start_state();
        Ok(Kitchen {
            engine,
            state,
            info: StepInfo::default(),
            horizon,
            seed: None,
            start,
            rng: AgentRng::seed_from_u64(0),
            lossless: None,
            featurizer: None,
        })
    }

    /// Puts the kitchen back at its start state (a random one, drawn from a ChaCha8 RNG that `seed`
    /// reseeds, with `start="random"`) and returns it.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<PyObject> {
        if let Some(s) = seed {
            self.seed = seed;
            self.rng = AgentRng::seed_from_u64(s);
        }
        starts::reset(&self.engine, &mut self.state, self.start, &mut self.rng);
        self.info = StepInfo::default();
        self.to_dict(py)
    }

    /// Advances one step; returns `(state, sparse_by_agent, shaped_by_agent, events_by_agent)`
    /// (`state` is None when `return_state` is false, which saves building the dict).
    #[pyo3(signature = (joint_action, return_state=true))]
    fn step(
        &mut self,
        py: Python<'_>,
        joint_action: &Bound<'_, PyAny>,
        return_state: bool,
    ) -> PyResult<(PyObject, Vec<f64>, Vec<f64>, PyObject)> {
        let n = self.engine.num_players();
        let joint = convert::joint_action(joint_action, n)?;
        self.engine.step(&mut self.state, &joint, &mut self.info);
        let state = if return_state {
            self.to_dict(py)?
        } else {
            py.None()
        };
        Ok((
            state,
            self.info.sparse[..n].to_vec(),
            self.info.shaped[..n].to_vec(),
            events_to_py(py, &self.info, n)?,
        ))
    }

    /// The current state in the reference's `to_dict` form.
    fn to_dict(&self, py: Python<'_>) -> PyResult<PyObject> {
        from_json(py, &self.engine.state_to_json(&self.state))
    }

    /// The current state as a `to_dict` dict (assign a dict to replace it; it is checked first).
    #[getter]
    fn get_state(&self, py: Python<'_>) -> PyResult<PyObject> {
        self.to_dict(py)
    }

    #[setter]
    fn set_state(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
        self.state = convert::state(&self.engine, state)?;
        Ok(())
    }

    /// The lossless encoding of the current state, `[2, width, height, 26]` (float32 or uint8).
    #[pyo3(signature = (dtype=None))]
    fn lossless(&mut self, py: Python<'_>, dtype: Option<&Bound<'_, PyAny>>) -> PyResult<PyObject> {
        let dtype = crate::obs::dtype(dtype, "lossless")?;
        if self.lossless.is_none() {
            self.lossless = Some(Encoder::new("lossless", &self.engine, self.horizon, 2)?);
        }
        encode(py, self.lossless.as_ref(), &self.state, dtype)
    }

    /// The featurized encoding of the current state, `[2, 96]` float32 (two pots).
    fn featurize(&mut self, py: Python<'_>) -> PyResult<PyObject> {
        if self.featurizer.is_none() {
            self.featurizer = Some(Encoder::new("featurized", &self.engine, self.horizon, 2)?);
        }
        encode(py, self.featurizer.as_ref(), &self.state, Dtype::F32)
    }

    /// The current state as an `overcooked_ai_py` `OvercookedState` (needs `overcooked_ai`).
    fn to_overcooked_ai(&self, py: Python<'_>) -> PyResult<PyObject> {
        let m = py.import("overcooked_ai_py.mdp.overcooked_mdp")?;
        let cls = m.getattr("OvercookedState")?;
        Ok(cls
            .call_method1("from_dict", (self.to_dict(py)?,))?
            .unbind())
    }

    /// Replaces the current state with an `overcooked_ai_py` `OvercookedState` (through `to_dict`).
    // The issue names this method; it reads into this kitchen, so it takes `self`.
    #[allow(clippy::wrong_self_convention)]
    fn from_overcooked_ai(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
        let d = state.call_method0("to_dict").map_err(|_| {
            value_error(
                "from_overcooked_ai: expected an OvercookedState (an object with to_dict())",
            )
        })?;
        self.set_state(&d)
    }

    /// Number of players.
    #[getter]
    fn num_players(&self) -> usize {
        self.engine.num_players()
    }

    /// Grid width.
    #[getter]
    fn width(&self) -> usize {
        self.engine.width()
    }

    /// Grid height.
    #[getter]
    fn height(&self) -> usize {
        self.engine.height()
    }

    /// The episode length the lossless urgency channel counts down from.
    #[getter]
    fn horizon(&self) -> u32 {
        self.horizon
    }

    /// A finite bound on every encoded value's magnitude for this layout.
    #[getter]
    fn obs_bound(&self) -> f32 {
        crate::obs::bound(&self.engine)
    }

    /// The current timestep.
    #[getter]
    fn timestep(&self) -> u64 {
        self.state.timestep as u64
    }

    /// The layout's name.
    #[getter]
    fn layout_name(&self) -> String {
        self.engine.layout().name.clone()
    }

    /// Whether the old (auto-cooking) dynamics are on.
    #[getter]
    fn old_dynamics(&self) -> bool {
        self.engine.layout().old_dynamics
    }

    /// The seed last given to `reset`, if any.
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// The terrain as the layout file's grid text.
    #[getter]
    fn grid(&self) -> String {
        self.engine.layout().grid_string()
    }

    /// An ASCII picture of the current state, players numbered 0 and 1 as the API numbers them.
    fn render(&self) -> String {
        kitchen::render_ascii_numbered(&self.engine, &self.state, 0)
    }

    /// An RGB picture of the current state, `[height * cell, width * cell, 3]` uint8, drawn like the
    /// web client's canvas.
    #[pyo3(signature = (cell=48))]
    fn render_rgb(&self, py: Python<'_>, cell: usize) -> PyResult<PyObject> {
        if !(8..=256).contains(&cell) {
            return Err(value_error(format!(
                "cell: {cell} pixels (expected 8 to 256)"
            )));
        }
        let (h, w, px) = crate::picture::draw(&self.engine, &self.state, cell);
        use numpy::PyArrayMethods;
        let arr = numpy::PyArray1::from_vec(py, px);
        Ok(arr.reshape([h, w, 3])?.into_any().unbind())
    }

    fn __repr__(&self) -> String {
        format!(
            "Kitchen({:?}, old_dynamics={}, timestep={})",
            self.engine.layout().name,
            self.engine.layout().old_dynamics,
            self.state.timestep
        )
    }
}

/// Both players' arrays of `state` in a new numpy array.
fn encode(
    py: Python<'_>,
    enc: Option<&Encoder>,
    state: &State,
    dtype: Dtype,
) -> PyResult<PyObject> {
    let enc = enc.ok_or_else(|| value_error("no encoder"))?;
    let mut shape = vec![2];
    shape.extend(enc.player_shape());
    let buf = Buffer::zeros(py, dtype, &shape);
    buf.with_slice(py, |s| match s {
        crate::obs::Slice::F32(o) => enc.encode(state, o),
        crate::obs::Slice::U8(o) => enc.encode(state, o),
    })?
    .map_err(value_error)?;
    Ok(buf.object(py))
}
