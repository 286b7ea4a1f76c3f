//! Estimator A: a T-SKIRT-style MAP fit of one skill's (a, γ, ρ = ln λ), anchored at the skill's last
//! observation, with analytic derivatives, Levenberg–Marquardt-damped Newton steps, warm starts and a
//! Laplace posterior (notes §3.2).
//!
//! The likelihood integrates the Wiener path out observation by observation: an old observation i is
//! scored against the marginal mean σ(κ_i·(a − γΔn_i − β)) with κ_i = (1 + π/8·λΔt_i)^−½, which keeps
//! E[v] = P meaningful and avoids the spurious λ penalty of integrating the unnormalised kernel.
//! Anchoring at the last observation (not at "now") is what removes the staleness bias (notes §2.2).
//!
//! Deviation from the notes [D]: the prior on (a, γ) is the Gaussian implied by α(0) ~ N(μ_a, σ_a²),
//! γ ~ N(μ_γ, σ_γ²) and n practices plus population diffusion up to the anchor, rather than an
//! independent N(μ_a, σ_a²) on a. It is the same prior the filter (estimator B) starts from, so the two
//! estimators answer the same question.

// Index loops mirror the derivative formulas of the notes; iterator rewrites obscure them.
#![allow(clippy::needless_range_loop)]

use crate::belief::{Belief, Priors};
use crate::linalg::{chol_solve3, cholesky3, spd_inverse3, Mat3};
use std::f64::consts::{LN_10, PI};

/// Lower and upper bound on ρ = ln λ: λ ∈ [1e-4, 10].
const RHO_BOUNDS: (f64, f64) = (-4.0 * LN_10, LN_10);
/// Gradient tolerance (sup norm) for convergence.
const GRAD_TOL: f64 = 1e-8;
/// Iteration cap of the damped Newton loop.
const MAX_ITER: usize = 50;

/// One observation of a skill: when, after how many earlier practices, the value, its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obs {
    /// Time (round index) of the observation.
    pub t: f64,
    /// Number of practices of this skill before this observation.
    pub n: u32,
    /// Observed reward ratio v ∈ [0, 1].
    pub v: f64,
    /// Weight w = 1/φ.
    pub w: f64,
}

/// Which parameters the fit may move; frozen ones stay at their prior value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapOptions {
    /// Fit γ (false: γ ≡ 0, the paper's zero-drift model).
    pub drift: bool,
    /// Fit ρ = ln λ (false: λ fixed at the population value).
    pub learn_lambda: bool,
}

impl Default for MapOptions {
    fn default() -> Self {
        MapOptions {
            drift: true,
            learn_lambda: true,
        }
    }
}

/// Result of one fit: the mode, its Laplace covariance and the anchor it refers to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapFit {
    /// Mode (a, γ, ρ): a is the logit after the anchor's practice count.
    pub psi: [f64; 3],
    /// Laplace covariance (Fisher information + prior precision + 1e-9 ridge, inverted).
    pub cov: Mat3,
    /// Anchor time t_ref (last observation time, 0 without observations).
    pub t_ref: f64,
    /// Damped Newton iterations used.
    pub iterations: usize,
    /// Whether the gradient tolerance was reached.
    pub converged: bool,
}

/// Objective value, gradient and Hessians of the negative log posterior at one ψ.
#[derive(Debug, Clone, Copy)]
pub struct Eval {
    /// NLP(ψ).
    pub value: f64,
    /// ∇NLP.
    pub grad: [f64; 3],
    /// Full Hessian ∇²NLP (may be indefinite far from the mode).
    pub hess: Mat3,
    /// Fisher-scoring form (drops ℓ_u∇²u; positive semi-definite plus the prior precision).
    pub fisher: Mat3,
}

/// Per-skill MAP estimator: keeps the skill's observation history and the last fit for warm starts.
#[derive(Debug, Clone)]
pub struct MapEstimator {
    priors: Priors,
    options: MapOptions,
    history: Vec<Obs>,
    practices: u32,
    fit: Option<MapFit>,
    fitted_practices: u32,
    dirty: bool,
}

impl MapEstimator {
    /// A fresh estimator with no observations.
    pub fn new(priors: Priors, options: MapOptions) -> Self {
        MapEstimator {
            priors,
            options,
            history: Vec::new(),
            practices: 0,
            fit: None,
            fitted_practices: 0,
            dirty: true,
        }
    }

    /// Records an observation at time t taken while practising (before learning); counts the practice.
    pub fn observe(&mut self, t: f64, v: f64, w: f64) {
        self.history.push(Obs {
            t,
            n: self.practices,
            v,
            w,
        });
        self.practices += 1;
        self.dirty = true;
    }

    /// The observation history, oldest first.
    pub fn history(&self) -> &[Obs] {
        &self.history
    }

    /// Number of practices so far.
    pub fn practices(&self) -> u32 {
        self.practices
    }

    /// Refits if new data arrived since the last fit (warm-started), and returns the fit.
    pub fn fit(&mut self) -> MapFit {
        if self.dirty || self.fit.is_none() {
            // The mode refers to the level after the anchor's practice count; new practices since
            // the last fit move it by γ each, so shift the warm start accordingly.
            let start = self.fit.map(|f| {
                let extra = f64::from(self.practices - self.fitted_practices);
                [f.psi[0] + f.psi[1] * extra, f.psi[1], f.psi[2]]
            });
            self.fit = Some(fit_map(
                &self.history,
                self.practices,
                &self.priors,
                self.options,
                start,
            ));
            self.fitted_practices = self.practices;
            self.dirty = false;
        }
        self.fit.expect("fit was just set")
    }

    /// Belief over (α, γ) at time `now`: the Laplace posterior propagated by λ̂·(now − t_ref).
    pub fn belief(&mut self, now: f64) -> Belief {
        let fit = self.fit();
        let lambda = fit.psi[2].exp();
        let gap = (now - fit.t_ref).max(0.0);
        Belief {
            m_alpha: fit.psi[0],
            m_gamma: fit.psi[1],
            s_aa: fit.cov[0][0] + lambda * gap,
            s_ag: fit.cov[0][1],
            s_gg: fit.cov[1][1],
            lambda,
        }
    }
}

/// Prior mean and precision of (a, γ) at the anchor, and of ρ; see the module doc for the (a, γ) part.
fn prior_terms(priors: &Priors, options: MapOptions, n: f64, t_ref: f64) -> ([f64; 3], Mat3) {
    let s_a2 = priors.sigma_a * priors.sigma_a + priors.lambda * t_ref;
    let mut mean = [priors.mu_a, 0.0, priors.lambda.ln()];
    let mut prec = [[0.0; 3]; 3];
    if options.drift && priors.sigma_gamma > 0.0 {
        let s_g2 = priors.sigma_gamma * priors.sigma_gamma;
        mean[0] += priors.mu_gamma * n;
        mean[1] = priors.mu_gamma;
        // Cov(a, γ) = [[s_a2 + n² s_g2, n s_g2], [n s_g2, s_g2]]; its determinant is s_a2·s_g2.
        let det = s_a2 * s_g2;
        prec[0][0] = s_g2 / det;
        prec[0][1] = -n * s_g2 / det;
        prec[1][0] = prec[0][1];
        prec[1][1] = (s_a2 + n * n * s_g2) / det;
    } else {
        prec[0][0] = 1.0 / s_a2;
    }
    prec[2][2] = 1.0 / (priors.sigma_rho * priors.sigma_rho);
    (mean, prec)
}

/// Negative log posterior with analytic gradient, full Hessian and Fisher form (notes §3.2).
pub fn evaluate(
    psi: &[f64; 3],
    history: &[Obs],
    practices: u32,
    priors: &Priors,
    options: MapOptions,
) -> Eval {
    let t_ref = history.last().map_or(0.0, |o| o.t);
    let (mean, prec) = prior_terms(priors, options, f64::from(practices), t_ref);
    let [a, gamma, rho] = *psi;
    let lam = rho.exp();
    let c = PI / 8.0;
    let beta = priors.beta;
    let mut value = 0.0;
    let mut grad = [0.0; 3];
    let mut hess = [[0.0; 3]; 3];
    let mut fisher = [[0.0; 3]; 3];
    for o in history {
        let dt = t_ref - o.t;
        let dn = f64::from(practices - o.n);
        let q = c * lam * dt;
        let kappa = 1.0 / (1.0 + q).sqrt();
        let k3 = kappa * kappa * kappa;
        let dk = -0.5 * q * k3;
        let ddk = dk + 0.75 * q * q * k3 * kappa * kappa;
        let mu = a - gamma * dn - beta;
        let u = kappa * mu;
        // One exp serves both σ(u) and softplus(u): ℓ = w·(v·u − softplus(u)).
        let e = (-u.abs()).exp();
        let s = if u >= 0.0 {
            1.0 / (1.0 + e)
        } else {
            e / (1.0 + e)
        };
        let softplus = u.max(0.0) + e.ln_1p();
        let lu = o.w * (o.v - s);
        let luu = -o.w * s * (1.0 - s);
        let du = [kappa, -kappa * dn, mu * dk];
        // ∇²u: only the ρ row/column is non-zero.
        let d2u_r = [dk, -dn * dk, mu * ddk];
        value -= o.w * (o.v * u - softplus);
        for i in 0..3 {
            grad[i] -= lu * du[i];
            for j in 0..3 {
                let outer = luu * du[i] * du[j];
                fisher[i][j] -= outer;
                hess[i][j] -= outer;
            }
            hess[i][2] -= lu * d2u_r[i];
            if i != 2 {
                hess[2][i] -= lu * d2u_r[i];
            }
        }
    }
    let d = [a - mean[0], gamma - mean[1], rho - mean[2]];
    for i in 0..3 {
        for j in 0..3 {
            value += 0.5 * d[i] * prec[i][j] * d[j];
            grad[i] += prec[i][j] * d[j];
            hess[i][j] += prec[i][j];
            fisher[i][j] += prec[i][j];
        }
    }
    let frozen = frozen_mask(options);
    for (i, &fz) in frozen.iter().enumerate() {
        if fz {
            grad[i] = 0.0;
            for j in 0..3 {
                for m in [&mut hess, &mut fisher] {
                    m[i][j] = 0.0;
                    m[j][i] = 0.0;
                }
            }
            hess[i][i] = 1.0;
            fisher[i][i] = 1.0;
        }
    }
    Eval {
        value,
        grad,
        hess,
        fisher,
    }
}

fn frozen_mask(options: MapOptions) -> [bool; 3] {
    [false, !options.drift, !options.learn_lambda]
}

/// The starting point: the previous mode if given, else a data-driven guess (frozen entries reset).
///
/// The cold guess matters: far from the data the posterior has a second, spurious mode with λ at its
/// upper bound (old observations discounted to nothing) that a descent from the prior mean can fall
/// into. A least-squares line through the clamped logits of v lands in the right basin.
fn start_point(
    history: &[Obs],
    priors: &Priors,
    options: MapOptions,
    practices: u32,
    start: Option<[f64; 3]>,
) -> [f64; 3] {
    let frozen = frozen_mask(options);
    let mut psi = start.unwrap_or_else(|| cold_start(history, priors, options, practices));
    let prior_rho = priors.lambda.ln();
    if frozen[1] || !psi[1].is_finite() {
        psi[1] = if options.drift { priors.mu_gamma } else { 0.0 };
    }
    if frozen[2] || !psi[2].is_finite() {
        psi[2] = prior_rho;
    }
    if !psi[0].is_finite() {
        psi[0] = priors.mu_a;
    }
    psi[2] = psi[2].clamp(RHO_BOUNDS.0, RHO_BOUNDS.1);
    psi
}

fn cold_start(history: &[Obs], priors: &Priors, options: MapOptions, practices: u32) -> [f64; 3] {
    let rho = priors.lambda.ln();
    if history.len() < 3 {
        let n = f64::from(practices);
        let g = if options.drift { priors.mu_gamma } else { 0.0 };
        return [priors.mu_a + g * n, g, rho];
    }
    let pts: Vec<(f64, f64)> = history
        .iter()
        .map(|o| {
            (
                f64::from(o.n),
                crate::numerics::logit(o.v.clamp(0.1, 0.9)) + priors.beta,
            )
        })
        .collect();
    let m = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / m, b + p.1 / m));
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = if options.drift && sxx > 0.0 {
        (sxy / sxx).clamp(-0.5, 1.0)
    } else {
        0.0
    };
    let a = my + slope * (f64::from(practices) - mx);
    [a, slope, rho]
}

/// Largest move per iteration of (a, γ, ρ); longer Newton steps are scaled down as a whole.
const STEP_CAP: [f64; 3] = [2.0, 0.3, 1.0];

/// Fits the mode by LM-damped Newton from `start` (or the prior) and returns it with its Laplace covariance.
pub fn fit_map(
    history: &[Obs],
    practices: u32,
    priors: &Priors,
    options: MapOptions,
    start: Option<[f64; 3]>,
) -> MapFit {
    let mut psi = start_point(history, priors, options, practices, start);
    let mut ev = evaluate(&psi, history, practices, priors, options);
    let mut damping = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < MAX_ITER {
        if ev.grad.iter().all(|g| g.abs() < GRAD_TOL) {
            converged = true;
            break;
        }
        iterations += 1;
        let mut accepted = false;
        for _ in 0..12 {
            let mut a = ev.hess;
            for (i, row) in a.iter_mut().enumerate() {
                row[i] += damping;
            }
            let Some(l) = cholesky3(&a) else {
                damping *= 10.0;
                continue;
            };
            let mut step = chol_solve3(&l, &[-ev.grad[0], -ev.grad[1], -ev.grad[2]]);
            let over = (0..3)
                .map(|i| step[i].abs() / STEP_CAP[i])
                .fold(1.0, f64::max);
            for x in &mut step {
                *x /= over;
            }
            let mut cand = [psi[0] + step[0], psi[1] + step[1], psi[2] + step[2]];
            cand[2] = cand[2].clamp(RHO_BOUNDS.0, RHO_BOUNDS.1);
            let cev = evaluate(&cand, history, practices, priors, options);
            // At the mode, value differences drown in rounding; a step that keeps the value (to
            // 1e-12 relative) and shrinks the gradient is progress too.
            let gmax = |e: &Eval| e.grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
            let flat = cev.value <= ev.value + 1e-12 * ev.value.abs().max(1.0);
            if cev.value < ev.value || (flat && gmax(&cev) < gmax(&ev)) {
                psi = cand;
                ev = cev;
                damping = (damping / 10.0).max(1e-12);
                accepted = true;
                break;
            }
            damping *= 10.0;
        }
        if !accepted {
            // No descent step exists at machine precision: we are at the mode (or on the ρ bound).
            converged = ev.grad.iter().all(|g| g.abs() < 1e-5);
            break;
        }
    }
    let mut info = ev.fisher;
    for (i, row) in info.iter_mut().enumerate() {
        row[i] += 1e-9;
    }
    let mut cov = spd_inverse3(&info).unwrap_or([[0.0; 3]; 3]);
    for (i, fz) in frozen_mask(options).iter().enumerate() {
        if *fz {
            for j in 0..3 {
                cov[i][j] = 0.0;
                cov[j][i] = 0.0;
            }
        }
    }
    MapFit {
        psi,
        cov,
        t_ref: history.last().map_or(0.0, |o| o.t),
        iterations,
        converged,
    }
}
