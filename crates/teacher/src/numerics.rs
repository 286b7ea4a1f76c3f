//! Scalar numerics shared by the estimators and the decision rules: a stable logistic link, its log,
//! the probit-style shrink factor κ(s²) and MacKay's closed form for E[σ(x)] under a Gaussian.
//!
//! Everything here is branch-light and allocation-free because the decision loop calls it per skill
//! per observation.

use std::f64::consts::PI;

/// `ln(1 + e^x)`, computed without overflow for large |x|.
#[inline]
pub fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

/// `ln σ(x) = −softplus(−x)`; finite for every finite x.
#[inline]
pub fn log_sigmoid(x: f64) -> f64 {
    -softplus(-x)
}

/// The logistic function σ(x) = 1/(1+e^−x), evaluated on the side that cannot overflow.
#[inline]
pub fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The inverse of σ, with p clamped into [1e-12, 1−1e-12] so that 0 and 1 give finite logits.
#[inline]
pub fn logit(p: f64) -> f64 {
    let p = p.clamp(1e-12, 1.0 - 1e-12);
    (p / (1.0 - p)).ln()
}

/// κ(s²) = (1 + π s²/8)^−½, the factor by which Gaussian uncertainty s² shrinks a logit.
#[inline]
pub fn kappa(s2: f64) -> f64 {
    1.0 / (1.0 + PI * s2.max(0.0) / 8.0).sqrt()
}

/// MacKay's approximation E[σ(x − β)] for x ~ N(m, s²): σ(κ(s²)(m − β)); within 4e-3 for s² ≤ 16.
#[inline]
pub fn expect_sigmoid(m: f64, s2: f64, beta: f64) -> f64 {
    sigmoid(kappa(s2) * (m - beta))
}

/// Log quasi-likelihood `w·[v ln σ(u) + (1−v) ln σ(−u)]` of an observation v ∈ [0,1] at logit u.
#[inline]
pub fn log_quasi_lik(v: f64, u: f64, w: f64) -> f64 {
    w * (v * log_sigmoid(u) + (1.0 - v) * log_sigmoid(-u))
}

/// One standard-normal draw by Box–Muller (rand 0.8 alone has no Normal distribution).
pub fn std_normal<R: rand::Rng + ?Sized>(rng: &mut R) -> f64 {
    // 1 − u keeps the argument of ln in (0, 1].
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_functions_are_stable_and_consistent() {
        for &x in &[-800.0, -30.0, -1.0, 0.0, 0.5, 30.0, 800.0] {
            let s = sigmoid(x);
            assert!((0.0..=1.0).contains(&s), "sigmoid({x}) = {s}");
            assert!(log_sigmoid(x).is_finite(), "log_sigmoid({x})");
            assert!((log_sigmoid(x) - log_sigmoid(-x) - x).abs() < 1e-9 * (1.0 + x.abs()));
        }
        assert!((logit(sigmoid(1.7)) - 1.7).abs() < 1e-12);
        assert_eq!(kappa(0.0), 1.0);
        assert!(kappa(8.0 / PI) - 1.0 / 2f64.sqrt() < 1e-15);
    }
}
