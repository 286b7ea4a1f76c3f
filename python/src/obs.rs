//! Which observation a caller asked for (none, lossless, featurized; float32 or uint8) and the
//! encoders that write it into numpy buffers the package owns.

use crate::value_error;
use encodings::{Element, EncodeError, Encoding, Featurizer, Lossless};
use kitchen::{Kitchen, State};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;

/// An encoder built once per kitchen.
pub enum Encoder {
    /// `lossless_state_encoding`.
    Lossless(Lossless),
    /// `featurize_state`.
    Featurized(Featurizer),
}

/// The numpy element type of an observation.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// `float32` (both encodings).
    F32,
    /// `uint8` (lossless only: every value is 0..=255).
    U8,
}

impl Encoder {
    /// The encoder named `name` (`"lossless"`, `"featurized"`) for `kitchen`.
    pub fn new(name: &str, kitchen: &Kitchen, horizon: u32, num_pots: usize) -> PyResult<Encoder> {
        match name {
            "lossless" => Ok(Encoder::Lossless(
                Lossless::new(kitchen, horizon).map_err(value_error)?,
            )),
            "featurized" => Ok(Encoder::Featurized(
                Featurizer::new(kitchen, num_pots).map_err(value_error)?,
            )),
            other => Err(value_error(format!(
                "encoding: unknown encoding {other:?} (expected None, \"lossless\" or \"featurized\")"
            ))),
        }
    }

    /// One player's array shape.
    pub fn player_shape(&self) -> Vec<usize> {
        match self {
            Encoder::Lossless(e) => e.player_shape(),
            Encoder::Featurized(e) => e.player_shape(),
        }
    }

    /// Values in both players' arrays.
    pub fn state_len(&self) -> usize {
        2 * match self {
            Encoder::Lossless(e) => e.player_len(),
            Encoder::Featurized(e) => e.player_len(),
        }
    }

    /// Writes player `player`'s array into `out`.
    pub fn encode_player<E: Element>(
        &self,
        state: &State,
        player: usize,
        out: &mut [E],
    ) -> Result<(), EncodeError> {
        match self {
            Encoder::Lossless(e) => e.encode_player(state, player, out),
            Encoder::Featurized(e) => e.encode_player(state, player, out),
        }
    }

    /// Writes both players' arrays, `[player][...]`, into `out`.
    pub fn encode<E: Element>(&self, state: &State, out: &mut [E]) -> Result<(), EncodeError> {
        match self {
            Encoder::Lossless(e) => e.encode_into(state, out),
            Encoder::Featurized(e) => e.encode_into(state, out),
        }
    }
}

/// A finite bound on the magnitude of every value either encoding writes for `kitchen`: positions
/// and deltas are below the grid's sides, counts at most the pot's capacity, cook times at most the
/// longest recipe time, and the rest are 0/1 masks.
pub fn bound(kitchen: &Kitchen) -> f32 {
    let times = kitchen.layout().recipes.times;
    let longest = times.iter().flatten().copied().max().unwrap_or(0) as usize;
    [
        kitchen.width(),
        kitchen.height(),
        longest,
        kitchen.max_ingredients(),
        1,
    ]
    .into_iter()
    .max()
    .unwrap_or(1) as f32
}

/// Reads a dtype name (`"float32"`, `"uint8"`; numpy dtypes too, through `str`).
pub fn dtype(obj: Option<&Bound<'_, PyAny>>, encoding: &str) -> PyResult<Dtype> {
    let Some(obj) = obj else {
        return Ok(Dtype::F32);
    };
    let name = match obj.getattr("__name__") {
        Ok(n) => n.str()?.to_string(),
        Err(_) => obj.str()?.to_string(),
    };
    match name.as_str() {
        "float32" => Ok(Dtype::F32),
        "uint8" if encoding == "lossless" => Ok(Dtype::U8),
        "uint8" => Err(value_error(
            "dtype: uint8 is only for the lossless encoding (featurized values are not integers)",
        )),
        other => Err(value_error(format!(
            "dtype: {other:?} is not supported (float32, or uint8 for lossless)"
        ))),
    }
}

/// A numpy buffer of either element type.
pub enum Buffer {
    /// float32 values.
    F32(Py<PyArrayDyn<f32>>),
    /// uint8 values.
    U8(Py<PyArrayDyn<u8>>),
}

impl Buffer {
    /// A zeroed buffer of `shape`.
    pub fn zeros(py: Python<'_>, dtype: Dtype, shape: &[usize]) -> Buffer {
        match dtype {
            Dtype::F32 => Buffer::F32(PyArrayDyn::zeros(py, shape, false).unbind()),
            Dtype::U8 => Buffer::U8(PyArrayDyn::zeros(py, shape, false).unbind()),
        }
    }

    /// The array as a Python object.
    pub fn object(&self, py: Python<'_>) -> PyObject {
        match self {
            Buffer::F32(a) => a.clone_ref(py).into_any(),
            Buffer::U8(a) => a.clone_ref(py).into_any(),
        }
    }

    /// Runs `f` on the buffer's elements (a borrow checked by numpy's borrow tracker).
    pub fn with_slice<R>(&self, py: Python<'_>, f: impl FnOnce(Slice<'_>) -> R) -> PyResult<R> {
        match self {
            Buffer::F32(a) => {
                let mut rw = a
                    .bind(py)
                    .try_readwrite()
                    .map_err(|e| value_error(format!("observation buffer: {e}")))?;
                let s = rw.as_slice_mut().map_err(value_error)?;
                Ok(f(Slice::F32(s)))
            }
            Buffer::U8(a) => {
                let mut rw = a
                    .bind(py)
                    .try_readwrite()
                    .map_err(|e| value_error(format!("observation buffer: {e}")))?;
                let s = rw.as_slice_mut().map_err(value_error)?;
                Ok(f(Slice::U8(s)))
            }
        }
    }
}

/// A mutable view of a [`Buffer`]'s elements.
pub enum Slice<'a> {
    /// float32 values.
    F32(&'a mut [f32]),
    /// uint8 values.
    U8(&'a mut [u8]),
}
