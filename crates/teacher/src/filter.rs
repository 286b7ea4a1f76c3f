//! Estimator B: the 2-D Laplace–Kalman filter over (α, γ) of one skill (notes §3.3).
//!
//! O(1) per update and no independence approximation, so no staleness bias: diffusion is applied to
//! the belief every round, an observation is absorbed by a 1-D Laplace step on α (the quasi-likelihood
//! only touches α), and practice moves α by γ through F = [[1,1],[0,1]].

use crate::belief::{Belief, Priors};
use crate::numerics::sigmoid;

/// Gaussian belief N(m, S) over x = (α, γ), updated in place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterEstimator {
    /// Mean (α, γ).
    pub m: [f64; 2],
    /// Covariance of (α, γ).
    pub s: [[f64; 2]; 2],
    /// Diffusion rate per round.
    pub lambda: f64,
    /// Item difficulty β.
    pub beta: f64,
}

impl FilterEstimator {
    /// The prior belief at time 0 (γ ~ N(μ_γ, σ_γ²); σ_γ = 0 gives the zero-drift model).
    pub fn new(priors: &Priors) -> Self {
        FilterEstimator {
            m: [priors.mu_a, priors.mu_gamma],
            s: [
                [priors.sigma_a * priors.sigma_a, 0.0],
                [0.0, priors.sigma_gamma * priors.sigma_gamma],
            ],
            lambda: priors.lambda,
            beta: priors.beta,
        }
    }

    /// Wiener diffusion over dt rounds: Var(α) += λ·dt.
    pub fn diffuse(&mut self, dt: f64) {
        self.s[0][0] += self.lambda * dt.max(0.0);
    }

    /// Absorbs an observation v with weight w by a Laplace step on α (the pre-learning level).
    pub fn observe(&mut self, v: f64, w: f64) {
        let z0 = self.m[0];
        let s = self.s[0][0].max(1e-12);
        let z = laplace_mode(z0, s, v, w, self.beta);
        let p = sigmoid(z - self.beta);
        let tau = w * p * (1.0 - p);
        let shift = (z - z0) / s;
        // S·e₁ is the first column of S.
        let col = [self.s[0][0], self.s[1][0]];
        self.m[0] += col[0] * shift;
        self.m[1] += col[1] * shift;
        let gain = tau / (1.0 + tau * s);
        for i in 0..2 {
            for j in 0..2 {
                self.s[i][j] -= col[i] * col[j] * gain;
            }
        }
    }

    /// The effect of one practice: α += γ (mean and covariance through F).
    pub fn learn(&mut self) {
        let [a, g] = self.m;
        self.m = [a + g, g];
        let [[saa, sag], [_, sgg]] = self.s;
        let naa = saa + 2.0 * sag + sgg;
        let nag = sag + sgg;
        self.s = [[naa, nag], [nag, sgg]];
    }

    /// The current belief.
    pub fn belief(&self) -> Belief {
        Belief {
            m_alpha: self.m[0],
            m_gamma: self.m[1],
            s_aa: self.s[0][0],
            s_ag: self.s[0][1],
            s_gg: self.s[1][1],
            lambda: self.lambda,
        }
    }
}

/// argmax_z −(z−z0)²/2s + w[v ln σ(z−β) + (1−v) ln σ(β−z)] by safeguarded 1-D Newton.
pub fn laplace_mode(z0: f64, s: f64, v: f64, w: f64, beta: f64) -> f64 {
    let mut z = z0;
    for _ in 0..50 {
        let p = sigmoid(z - beta);
        let g = -(z - z0) / s + w * (v - p);
        let h = -1.0 / s - w * p * (1.0 - p);
        // The objective is strictly concave, so the Newton step is an ascent direction; the step is
        // capped because far in the tails the curvature underestimates the distance to the mode.
        let step = (-g / h).clamp(-5.0, 5.0);
        z += step;
        if step.abs() < 1e-10 {
            break;
        }
    }
    z
}
