//! Python objects to and from the kitchen's values: the reference's `to_dict` state form (plain
//! dicts, lists, numbers) through `serde_json::Value`, and actions in every form the reference uses.

use crate::value_error;
use kitchen::Action;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

/// Deepest nesting accepted from Python (a state dict is four levels deep).
const MAX_DEPTH: usize = 32;

/// A Python value (dict, list, tuple, str, int, float, bool, None) as JSON; `path` names where it is.
pub fn to_json(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    to_json_at(obj, path, 0)
}

fn to_json_at(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Value> {
    if depth > MAX_DEPTH {
        return Err(value_error(format!("{path}: nested too deeply")));
    }
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.downcast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() || is_integer_like(obj) {
        let i: i64 = obj
            .extract()
            .map_err(|_| value_error(format!("{path}: integer out of range")))?;
        return Ok(Value::from(i));
    }
    if obj.is_instance_of::<PyFloat>() {
        let f: f64 = obj.extract()?;
        return Ok(kitchen::number_to_json(f));
    }
    if let Ok(s) = obj.downcast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.downcast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_error(format!("{path}: dict keys must be strings")))?;
            let sub = format!("{path}.{key}");
            m.insert(key, to_json_at(&v, &sub, depth + 1)?);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            out.push(to_json_at(&v?, &format!("{path}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(out));
    }
    Err(PyTypeError::new_err(format!(
        "{path}: cannot read a {} (expected dict, list, tuple, str, int, float, bool or None)",
        obj.get_type().name()?
    )))
}

/// Whether `obj` converts losslessly to an integer (`__index__`, as numpy's integer scalars do).
fn is_integer_like(obj: &Bound<'_, PyAny>) -> bool {
    !obj.is_instance_of::<PyFloat>() && obj.hasattr("__index__").unwrap_or(false)
}

/// A `to_dict` state read from Python and checked against `engine`'s layout, with room reserved so
/// stepping it never allocates.
pub fn state(engine: &kitchen::Kitchen, obj: &Bound<'_, PyAny>) -> PyResult<kitchen::State> {
    let v = to_json(obj, "state")?;
    let mut s = engine
        .state_from_json(&v)
        .map_err(|e| value_error(format!("state: {e}")))?;
    engine.reserve(&mut s);
    Ok(s)
}

/// JSON as plain Python objects (dicts, lists, ints, floats, strs, None).
pub fn from_json(py: Python<'_>, v: &Value) -> PyResult<PyObject> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => match n.as_i64() {
            Some(i) => i.into_pyobject(py)?.into_any().unbind(),
            None => n
                .as_f64()
                .unwrap_or(f64::NAN)
                .into_pyobject(py)?
                .into_any()
                .unbind(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(xs) => {
            let items = xs
                .iter()
                .map(|x| from_json(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, from_json(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// One action: an index 0-5 in the reference's order, `(dx, dy)`, `"interact"` or `"stay"`.
/// `what` names the action in an error (`joint_action[1]`).
pub fn action(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Action> {
    if !obj.is_instance_of::<PyBool>() {
        if let Ok(i) = obj.extract::<i64>() {
            return action_index(i, what);
        }
    }
    if let Ok(s) = obj.extract::<String>() {
        if s.eq_ignore_ascii_case("stay") {
            return Ok(Action::Stay);
        }
    }
    let v = to_json(obj, what).map_err(|_| bad_action(obj, what))?;
    kitchen::action_from_json(&v).map_err(|_| bad_action(obj, what))
}

fn bad_action(obj: &Bound<'_, PyAny>, what: &str) -> PyErr {
    let shown = obj.repr().map(|r| r.to_string()).unwrap_or_default();
    value_error(format!(
        "{what}: unknown action {shown} (expected an index 0-5, (dx, dy) with one of (0, -1), (0, 1), \
         (1, 0), (-1, 0), (0, 0), or \"interact\")"
    ))
}

/// The action with index `i` in the reference's `INDEX_TO_ACTION` order.
pub fn action_index(i: i64, what: &str) -> PyResult<Action> {
    usize::try_from(i)
        .ok()
        .and_then(Action::from_index)
        .ok_or_else(|| value_error(format!("{what}: action index {i} is not in 0-5")))
}

/// A joint action for `players` players: a sequence of actions, one per player.
pub fn joint_action(obj: &Bound<'_, PyAny>, players: usize) -> PyResult<Vec<Action>> {
    if obj.is_instance_of::<PyString>() {
        return Err(value_error(
            "joint_action: expected one action per player, got a string",
        ));
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| value_error("joint_action: expected a sequence with one action per player"))?
        .collect::<PyResult<_>>()?;
    if items.len() != players {
        return Err(value_error(format!(
            "joint_action: {} actions for {players} players",
            items.len()
        )));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, a)| action(a, &format!("joint_action[{i}]")))
        .collect()
}

/// An action in the reference's JSON form as Python: `(dx, dy)` or `"interact"`.
pub fn action_to_py(py: Python<'_>, a: Action) -> PyResult<PyObject> {
    match kitchen::action_to_json(a) {
        Value::Array(xs) => {
            let dx = xs[0].as_i64().unwrap_or(0);
            let dy = xs[1].as_i64().unwrap_or(0);
            Ok(PyTuple::new(py, [dx, dy])?.into_any().unbind())
        }
        other => from_json(py, &other),
    }
}
