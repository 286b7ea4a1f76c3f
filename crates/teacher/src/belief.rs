//! The shared vocabulary of the estimators: the prior hyperparameters and the Gaussian belief over
//! (α, γ) that both estimators hand to the decision rules.
//!
//! Keeping one `Belief` type lets the decision rules stay ignorant of how the belief was obtained
//! (MAP + Laplace or the Laplace–Kalman filter).

use crate::numerics::{expect_sigmoid, sigmoid};

/// Prior hyperparameters of one skill's proficiency model (logit scale, one round = one time unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Priors {
    /// Prior mean of the logit α at the first practice (μ_a).
    pub mu_a: f64,
    /// Prior standard deviation of α at the first practice (σ_a).
    pub sigma_a: f64,
    /// Prior mean of the learning rate γ, logit per practice (μ_γ; the most influential hyperparameter).
    pub mu_gamma: f64,
    /// Prior standard deviation of γ (σ_γ).
    pub sigma_gamma: f64,
    /// Population Wiener diffusion rate λ per round; the filter uses it as is, the MAP fit as prior median.
    pub lambda: f64,
    /// Prior standard deviation of ρ = ln λ in the MAP fit (σ_ρ).
    pub sigma_rho: f64,
    /// Item difficulty β (fixed: only α − β is identifiable).
    pub beta: f64,
    /// Observation weight w = 1/φ (φ = dispersion of v; 1/M for a ratio of M counts).
    pub weight: f64,
}

impl Default for Priors {
    /// Defaults calibrated on the abstract simulated students (see docs/teaching.md): starting logit
    /// about −1.5, learning rate prior N(0.4, 0.3²) (μ_γ calibrated on held-out seeds), λ = 0.05, v a ratio of 5 counts (w = 5).
    fn default() -> Self {
        Priors {
            mu_a: -1.5,
            sigma_a: 1.5,
            mu_gamma: 0.4,
            sigma_gamma: 0.3,
            lambda: 0.05,
            sigma_rho: 1.0,
            beta: 0.0,
            weight: 5.0,
        }
    }
}

impl Priors {
    /// The same priors with the drift switched off (γ ≡ 0), as the paper's literal model states.
    pub fn without_drift(self) -> Self {
        Priors {
            mu_gamma: 0.0,
            sigma_gamma: 0.0,
            ..self
        }
    }

    /// Checks that every field is finite and every scale is non-negative (λ, w strictly positive).
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("mu_a", self.mu_a),
            ("sigma_a", self.sigma_a),
            ("mu_gamma", self.mu_gamma),
            ("sigma_gamma", self.sigma_gamma),
            ("lambda", self.lambda),
            ("sigma_rho", self.sigma_rho),
            ("beta", self.beta),
            ("weight", self.weight),
        ];
        for (name, x) in fields {
            if !x.is_finite() {
                return Err(format!("prior {name} is not finite ({x})"));
            }
        }
        if self.sigma_a <= 0.0 || self.sigma_gamma < 0.0 || self.sigma_rho <= 0.0 {
            return Err("prior standard deviations must be positive (sigma_gamma may be 0)".into());
        }
        if self.lambda <= 0.0 || self.weight <= 0.0 {
            return Err(format!(
                "lambda ({}) and weight ({}) must be positive",
                self.lambda, self.weight
            ));
        }
        Ok(())
    }
}

/// Gaussian belief over (α, γ) of one skill at the current time, with the diffusion rate to use ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Belief {
    /// Posterior mean of the current logit α.
    pub m_alpha: f64,
    /// Posterior mean of the learning rate γ.
    pub m_gamma: f64,
    /// Var(α).
    pub s_aa: f64,
    /// Cov(α, γ).
    pub s_ag: f64,
    /// Var(γ).
    pub s_gg: f64,
    /// Diffusion rate λ per round used for look-ahead.
    pub lambda: f64,
}

impl Belief {
    /// Posterior-mean proficiency E[σ(α − β)] (MacKay closed form).
    pub fn proficiency(&self, beta: f64) -> f64 {
        expect_sigmoid(self.m_alpha, self.s_aa, beta)
    }

    /// Plug-in proficiency σ(m_α − β).
    pub fn plug_in(&self, beta: f64) -> f64 {
        sigmoid(self.m_alpha - beta)
    }
}
