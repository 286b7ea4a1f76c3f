//! The policy network: a multi-layer perceptron, ReLU between layers, raw logits out.
//!
//! Weights start as Keras's `Dense` defaults (Glorot-uniform weights, zero biases) drawn from the
//! seeded ChaCha8 generator the caller passes, never from candle's own (unseeded) random source.

use candle_core::{DType, Device, Module, Tensor, Var};
use candle_nn::Linear;
use rand::Rng;

use crate::BcError;

/// One trainable fully connected layer: `weight` is `outputs × inputs`, `y = x Wᵀ + b`.
#[derive(Debug)]
pub struct Layer {
    /// `[outputs, inputs]`.
    pub weight: Var,
    /// `[outputs]`.
    pub bias: Var,
}

/// An MLP `widths[0] → widths[1] → … → widths[last]`, ReLU after every layer but the last.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<Layer>,
    device: Device,
}

impl Mlp {
    /// A fresh network with Glorot-uniform weights (limit √(6 / (in + out))) and zero biases.
    pub fn new(widths: &[usize], rng: &mut impl Rng) -> Result<Mlp, BcError> {
        if widths.len() < 2 || widths.contains(&0) {
            return Err(BcError::Shape(format!(
                "an MLP needs at least two non-zero widths, got {widths:?}"
            )));
        }
        let device = Device::Cpu;
        let mut layers = Vec::with_capacity(widths.len() - 1);
        for w in widths.windows(2) {
            let (inputs, outputs) = (w[0], w[1]);
            let limit = (6.0 / (inputs + outputs) as f64).sqrt() as f32;
            let weights: Vec<f32> = (0..inputs * outputs)
                .map(|_| rng.gen_range(-limit..limit))
                .collect();
            layers.push(Layer {
                weight: Var::from_vec(weights, (outputs, inputs), &device)?,
                bias: Var::zeros(outputs, DType::F32, &device)?,
            });
        }
        Ok(Mlp { layers, device })
    }

    /// The layers, first to last.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Every trainable variable, layer by layer (weight, then bias).
    pub fn vars(&self) -> Vec<Var> {
        self.layers
            .iter()
            .flat_map(|l| [l.weight.clone(), l.bias.clone()])
            .collect()
    }

    /// Input width.
    pub fn inputs(&self) -> usize {
        self.layers[0].weight.dims()[1]
    }

    /// Output width.
    pub fn outputs(&self) -> usize {
        self.layers[self.layers.len() - 1].weight.dims()[0]
    }

    /// The device the weights live on (always the CPU).
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Logits `[batch, outputs]` for inputs `[batch, inputs]`, differentiable in the weights.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, BcError> {
        let mut h = x.clone();
        for (i, l) in self.layers.iter().enumerate() {
            let lin = Linear::new(
                l.weight.as_tensor().clone(),
                Some(l.bias.as_tensor().clone()),
            );
            h = lin.forward(&h)?;
            if i + 1 < self.layers.len() {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    /// Logits for `n` row-major observations, as plain numbers (`n × outputs`).
    pub fn logits(&self, inputs: &[f32]) -> Result<Vec<f32>, BcError> {
        let n = inputs.len() / self.inputs();
        if n * self.inputs() != inputs.len() {
            return Err(BcError::Width {
                expected: self.inputs(),
                got: inputs.len() % self.inputs(),
            });
        }
        let x = Tensor::from_slice(inputs, (n, self.inputs()), &self.device)?;
        Ok(self.forward(&x)?.flatten_all()?.to_vec1::<f32>()?)
    }

    /// A copy of every weight and bias, in [`Mlp::vars`] order.
    pub fn snapshot(&self) -> Result<Vec<Vec<f32>>, BcError> {
        self.vars()
            .iter()
            .map(|v| Ok(v.as_tensor().flatten_all()?.to_vec1::<f32>()?))
            .collect()
    }

    /// Puts back weights taken by [`Mlp::snapshot`].
    pub fn restore(&self, snapshot: &[Vec<f32>]) -> Result<(), BcError> {
        for (v, values) in self.vars().iter().zip(snapshot) {
            let t = Tensor::from_slice(values, v.shape(), &self.device)?;
            v.set(&t)?;
        }
        Ok(())
    }
}
