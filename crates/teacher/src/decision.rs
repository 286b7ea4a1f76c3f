//! One-step look-ahead scores of "practise skill k next" (notes §3.5): the paper's literal gain, the
//! counterfactual gain with learned learning rates, and its Thompson-sampled version.
//!
//! Why the counterfactual: with zero drift the paper's gain reduces to the Jensen term
//! ½P(1−P)(1−2P)·s², which favours the weakest, noisiest skill whether or not it is being learned.
//! Scoring E[P⁺ | teach k] − E[P⁺ | don't teach k] instead values the learning rate times the room
//! left to improve; Thompson sampling on γ keeps a pessimistic prior from locking a skill out.

use crate::belief::Belief;
use crate::numerics::{expect_sigmoid, sigmoid, std_normal};

/// Look-ahead settings shared by all rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookahead {
    /// Item difficulty β.
    pub beta: f64,
    /// Time step to the next evaluation (one round).
    pub dt: f64,
    /// Modelled forgetting per untaught round f (0 when not modelled).
    pub forgetting: f64,
}

impl Default for Lookahead {
    fn default() -> Self {
        Lookahead {
            beta: 0.0,
            dt: 1.0,
            forgetting: 0.0,
        }
    }
}

/// G^paper = E[σ(α⁺ − β)] − σ(m_α − β), α⁺ ~ N(m_α + m_γ, S_αα + 2S_αγ + S_γγ + λdt): plug-in P_t.
pub fn gain_paper(b: &Belief, la: &Lookahead) -> f64 {
    let var = b.s_aa + 2.0 * b.s_ag + b.s_gg + b.lambda * la.dt;
    expect_sigmoid(b.m_alpha + b.m_gamma, var, la.beta) - sigmoid(b.m_alpha - la.beta)
}

/// G^cf = E[σ(α⁺ − β) | teach] − E[σ(α⁻ − β) | don't teach], the one-step Bayes-greedy gain.
pub fn gain_counterfactual(b: &Belief, la: &Lookahead) -> f64 {
    let teach_var = b.s_aa + 2.0 * b.s_ag + b.s_gg + b.lambda * la.dt;
    let rest_var = b.s_aa + b.lambda * la.dt;
    expect_sigmoid(b.m_alpha + b.m_gamma, teach_var, la.beta)
        - expect_sigmoid(b.m_alpha - la.forgetting * la.dt, rest_var, la.beta)
}

/// G^cf with γ fixed at a draw γ̃ and α conditioned on it (the Thompson-sampling score).
pub fn gain_given_gamma(b: &Belief, la: &Lookahead, gamma: f64) -> f64 {
    let (shift, var) = if b.s_gg > 0.0 {
        let reg = b.s_ag / b.s_gg;
        (
            reg * (gamma - b.m_gamma),
            (b.s_aa - b.s_ag * b.s_ag / b.s_gg).max(0.0),
        )
    } else {
        (0.0, b.s_aa)
    };
    let var = var + b.lambda * la.dt;
    let m = b.m_alpha + shift;
    expect_sigmoid(m + gamma, var, la.beta)
        - expect_sigmoid(m - la.forgetting * la.dt, var, la.beta)
}

/// Draws γ̃ ~ N(m_γ, S_γγ) and returns the conditioned gain.
pub fn gain_thompson<R: rand::Rng + ?Sized>(b: &Belief, la: &Lookahead, rng: &mut R) -> f64 {
    let gamma = b.m_gamma + b.s_gg.max(0.0).sqrt() * std_normal(rng);
    gain_given_gamma(b, la, gamma)
}

/// Index of the largest weighted score; ties go to the lowest index (NaN scores never win).
pub fn argmax_weighted(scores: &[f64], weights: &[f64]) -> usize {
    let mut best = 0;
    let mut best_val = f64::NEG_INFINITY;
    for (k, (&s, &w)) in scores.iter().zip(weights).enumerate() {
        let val = w * s;
        if val > best_val {
            best = k;
            best_val = val;
        }
    }
    best
}
