//! The Rust side of the `coach-kitchen` Python package (module `coach_kitchen._native`).
//!
//! # Why this crate exists
//!
//! People who train Overcooked partners work in Python. This crate hands them coach's exact kitchen,
//! its two observation encodings and its bots through PyO3, and nothing else: it only adapts types
//! (Python dicts and tuples to kitchen values, numpy buffers to encoder outputs, errors to Python
//! exceptions). Every rule lives in `kitchen`, `encodings` and `bots`; the Python wrappers (gymnasium,
//! PettingZoo) live in `python/coach_kitchen/`.
//!
//! # What it owns
//!
//! - [`convert`]: Python objects to and from the reference's `to_dict` form and actions.
//! - [`single`]: `Kitchen`, one game stepped from Python.
//! - [`vector`]: `VectorKitchen`, N games stepped in one call with the GIL released, on one pool.
//! - [`obs`]: which encoding a caller asked for and the numpy buffers it is written into.
//! - [`agents`]: `Bot`, a coach agent acting on a Python-side state.
//! - [`starts`]: seeded random start states.
//!
//! **Invariants:** bad input from Python (an unknown layout, a wrong action, a wrong array shape, a
//! malformed state dict) raises a Python exception naming what and where; nothing here panics on it.

pub mod agents;
pub mod convert;
pub mod obs;
pub mod picture;
pub mod pool;
pub mod single;
pub mod starts;
pub mod vector;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A `ValueError` with `msg`.
pub(crate) fn value_error(msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}

/// Loads a layout by name or path (the `layouts` search order) with `old_dynamics` if given.
pub(crate) fn load_kitchen(layout: &str, old_dynamics: Option<bool>) -> PyResult<kitchen::Kitchen> {
    let mut l = layouts::find(layout, &[]).map_err(value_error)?;
    if let Some(old) = old_dynamics {
        l = l.with_old_dynamics(old).map_err(value_error)?;
    }
    kitchen::Kitchen::new(l).map_err(value_error)
}

/// The names of the built-in layouts.
#[pyfunction]
fn layout_names() -> Vec<&'static str> {
    layouts::builtin_names()
}

/// The names of coach's agents (`onnx:PATH` and `plan:FILE` are accepted too).
#[pyfunction]
fn bot_names() -> Vec<&'static str> {
    bots::NAMES.to_vec()
}

/// The module `coach_kitchen._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<single::Kitchen>()?;
    m.add_class::<vector::VectorKitchen>()?;
    m.add_class::<agents::Bot>()?;
    m.add_function(wrap_pyfunction!(layout_names, m)?)?;
    m.add_function(wrap_pyfunction!(bot_names, m)?)?;
    m.add("ACTION_NAMES", ACTION_NAMES.to_vec())?;
    m.add(
        "EVENT_NAMES",
        kitchen::Event::ALL
            .iter()
            .map(|e| e.name())
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}

/// The six actions' names in the reference's index order.
const ACTION_NAMES: [&str; 6] = ["north", "south", "east", "west", "stay", "interact"];
