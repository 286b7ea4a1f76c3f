//! Examples for behaviour cloning: one observation vector and the action taken from it.
//!
//! The inputs sit in one row-major buffer (`len × dim`), labels are action indices in the
//! reference's order (N, S, E, W, stay, interact = [`kitchen::Action::ALL`]).

use kitchen::Action;

use crate::BcError;

/// A set of (observation, action) examples of one observation width, in insertion order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dataset {
    dim: usize,
    inputs: Vec<f32>,
    labels: Vec<u32>,
}

impl Dataset {
    /// An empty dataset of observations `dim` floats wide.
    pub fn new(dim: usize) -> Dataset {
        Dataset {
            dim,
            inputs: Vec::new(),
            labels: Vec::new(),
        }
    }

    /// Appends one example; the observation must be `dim` wide and finite.
    pub fn push(&mut self, obs: &[f32], action: Action) -> Result<(), BcError> {
        if obs.len() != self.dim {
            return Err(BcError::Width {
                expected: self.dim,
                got: obs.len(),
            });
        }
        if let Some(i) = obs.iter().position(|x| !x.is_finite()) {
            return Err(BcError::NotFinite {
                example: self.len(),
                feature: i,
            });
        }
        self.inputs.extend_from_slice(obs);
        self.labels.push(action.index() as u32);
        Ok(())
    }

    /// Appends every example of `other` (same width).
    pub fn extend(&mut self, other: &Dataset) -> Result<(), BcError> {
        if other.dim != self.dim {
            return Err(BcError::Width {
                expected: self.dim,
                got: other.dim,
            });
        }
        self.inputs.extend_from_slice(&other.inputs);
        self.labels.extend_from_slice(&other.labels);
        Ok(())
    }

    /// Number of examples.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are no examples.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Observation width.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Observation `i`.
    pub fn input(&self, i: usize) -> &[f32] {
        &self.inputs[i * self.dim..(i + 1) * self.dim]
    }

    /// Action index of example `i`.
    pub fn label(&self, i: usize) -> u32 {
        self.labels[i]
    }

    /// All observations, row-major.
    pub fn inputs(&self) -> &[f32] {
        &self.inputs
    }

    /// All action indices.
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// How many examples have each action, in action-index order.
    pub fn action_counts(&self) -> [usize; 6] {
        let mut c = [0; 6];
        for &l in &self.labels {
            c[l as usize] += 1;
        }
        c
    }

    /// The examples `range`, in order.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Dataset {
        Dataset {
            dim: self.dim,
            inputs: self.inputs[range.start * self.dim..range.end * self.dim].to_vec(),
            labels: self.labels[range].to_vec(),
        }
    }

    /// Splits off the last `fraction` of the examples, as Keras's `validation_split` does (taken
    /// before any shuffling, so with examples in game order the validation set is the last games):
    /// `(training, validation)`, the validation part `floor(len × fraction)` long.
    pub fn split_validation(&self, fraction: f64) -> (Dataset, Dataset) {
        let n_val = ((self.len() as f64) * fraction.clamp(0.0, 1.0)).floor() as usize;
        let cut = self.len() - n_val;
        (self.slice(0..cut), self.slice(cut..self.len()))
    }
}
