//! `Bot`: one of coach's agents (`greedy`, the role bots, `expert`, `onnx:PATH`, `plan:FILE`) acting
//! on a Python-side state, with its own seeded RNG.

use crate::convert;
use crate::single::Kitchen;
use crate::{load_kitchen, value_error};
use bots::{Agent, AgentRng};
use kitchen::Kitchen as Engine;
use pyo3::prelude::*;
use rand::SeedableRng;
use std::sync::{LazyLock, Mutex};

/// Reads the files `onnx:` and `plan:` names point at (the Python process's file system).
fn read_file(path: &str) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| e.to_string())
}

/// What every `Bot` and `VectorKitchen` partner of the process builds from: the files, one motion
/// planner per layout and kind while an agent plans with it, and each `onnx:` file parsed once.
static FILES: LazyLock<bots::Cached<bots::FileReader>> =
    LazyLock::new(|| bots::Cached::new(read_file as bots::FileReader));

/// The process's shared agent resources ([`FILES`]).
pub(crate) fn files() -> &'static bots::Cached<bots::FileReader> {
    &FILES
}

/// A coach agent for one layout.
#[pyclass(module = "coach_kitchen._native", name = "Bot")]
pub struct Bot {
    name: String,
    engine: Engine,
    /// Behind a lock because agents are `Send` but not `Sync` (Python objects may be shared).
    agent: Mutex<Box<dyn Agent>>,
    rng: AgentRng,
    seed: u64,
}

#[pymethods]
impl Bot {
    /// The agent `name` for `layout` (a name, a path, or a `Kitchen`), drawing from a ChaCha8 RNG
    /// seeded with `seed`.
    #[new]
    #[pyo3(signature = (name, layout, seed=0, horizon=400, old_dynamics=None))]
    fn new(
        name: &str,
        layout: &Bound<'_, PyAny>,
        seed: u64,
        horizon: u32,
        old_dynamics: Option<bool>,
    ) -> PyResult<Bot> {
        let engine = match layout.downcast::<Kitchen>() {
            Ok(k) => k.borrow().engine.clone(),
            Err(_) => {
                let l: String = layout.extract().map_err(|_| {
                    value_error("layout: expected a layout name, a path or a Kitchen")
                })?;
                load_kitchen(&l, old_dynamics)?
            }
        };
        let agent = bots::build_with(name, &engine, horizon, files())
            .map_err(|e| value_error(format!("bot {name:?}: {e}")))?;
        Ok(Bot {
            name: name.to_string(),
            engine,
            agent: Mutex::new(agent),
            rng: AgentRng::seed_from_u64(seed),
            seed,
        })
    }

    /// The action index (0-5) of player `me` in `state`: a `Kitchen` (its current state) or a
    /// `to_dict` dict.
    fn act(&mut self, state: &Bound<'_, PyAny>, me: usize) -> PyResult<usize> {
        if me >= self.engine.num_players() {
            return Err(value_error(format!(
                "me: player {me} does not exist ({} players)",
                self.engine.num_players()
            )));
        }
        let mut agent = self
            .agent
            .lock()
            .map_err(|_| value_error("bot: poisoned by an earlier panic"))?;
        let action = match state.downcast::<Kitchen>() {
            Ok(k) => {
                let k = k.borrow();
                agent.act(&self.engine, &k.state, me, &mut self.rng)
            }
            Err(_) => {
                let s = convert::state(&self.engine, state)?;
                agent.act(&self.engine, &s, me, &mut self.rng)
            }
        };
        if let Some(why) = agent.take_failure() {
            return Err(value_error(format!("bot {:?}: {why}", self.name)));
        }
        Ok(action.index())
    }

    /// The action of player `me` in the reference's form: `(dx, dy)` or `"interact"`.
    fn act_reference(
        &mut self,
        py: Python<'_>,
        state: &Bound<'_, PyAny>,
        me: usize,
    ) -> PyResult<PyObject> {
        let i = self.act(state, me)?;
        convert::action_to_py(py, convert::action_index(i as i64, "action")?)
    }

    /// Forgets per-episode memory and reseeds the RNG (with `seed`, else the last seed).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, seed: Option<u64>) {
        if let Some(s) = seed {
            self.seed = s;
        }
        self.rng = AgentRng::seed_from_u64(self.seed);
        if let Ok(mut a) = self.agent.lock() {
            a.reset();
        }
    }

    /// The agent's name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    fn __repr__(&self) -> String {
        format!("Bot({:?}, seed={})", self.name, self.seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bots::{PlannerKind, Resources};
    use std::sync::Arc;

    /// Greedy agents built for the process, as `Bot` and `VectorKitchen` build them, plan with one
    /// planner and share one set of tables (their kept choices) per layout, and both go when the
    /// agents do.
    #[test]
    fn agents_of_the_process_share_one_planner_per_layout() {
        let engine = load_kitchen("coordination_ring", Some(true)).unwrap();
        let agents: Vec<_> = (0..3)
            .map(|_| bots::build_with("greedy", &engine, 400, files()).unwrap())
            .collect();
        let shared = files().planner(engine.layout(), PlannerKind::Reference);
        let tables = files().greedy(&engine);
        assert!(Arc::ptr_eq(tables.planner(), &shared));
        // The three agents, this handle, and no other copy of the tables (which hold the planner).
        assert_eq!(Arc::strong_count(&tables), 4);
        assert_eq!(Arc::strong_count(&shared), 2);
        drop((agents, tables));
        assert_eq!(
            Arc::strong_count(&shared),
            1,
            "the cache holds planners and tables weakly"
        );
    }
}
