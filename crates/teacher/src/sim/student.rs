//! Abstract simulated students (notes §4.1): an additive learner with forgetting in logit space, with
//! the scenario deciding the learning rates, and the S3 "lazy" dynamics under full assistance.
//!
//! The observation is taken while practising, at the pre-learning level, as v = Binomial(5, σ(θ))/5.

use crate::numerics::{sigmoid, std_normal};
use rand::Rng;
use std::fmt;
use std::str::FromStr;

/// Trials behind one observation: v = Binomial(M, P)/M, so the dispersion is φ = 1/M.
pub const TRIALS_PER_OBS: u32 = 5;
/// Logit lost per round by every untaught skill.
pub const FORGETTING: f64 = 0.02;
/// Standard deviation of the per-practice learning noise.
pub const LEARN_NOISE: f64 = 0.05;
/// Share ε of the learning rate a student keeps when the robot does the whole task (S3).
pub const LAZY_EPSILON: f64 = 0.2;
/// Base learning rate η̄ of the symmetric scenarios (logit per practice).
pub const BASE_RATE: f64 = 0.25;

/// A population of students (all have K = 2 sub-skills).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scenario {
    /// Both skills learned at η̄·LogNormal(0, 0.2).
    Sym,
    /// Skill 0 fast (0.45), skill 1 slow (0.12), each ×LogNormal(0, 0.2).
    Asym,
    /// η̄·LogNormal(0, 0.6) per skill: which one is faster varies by student.
    Hetero,
    /// Skill 1 cannot be learned (η = 0) and starts low, θ₁(0) ~ N(−2.5, 0.3²).
    Unlearnable,
    /// Sym rates, and a student-specific ε ~ U(0, 0.4) under full assistance (S3 variant).
    Lazy,
}

impl Scenario {
    /// Every scenario, in display order.
    pub const ALL: [Scenario; 5] = [
        Scenario::Sym,
        Scenario::Asym,
        Scenario::Hetero,
        Scenario::Unlearnable,
        Scenario::Lazy,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Sym => "sym",
            Scenario::Asym => "asym",
            Scenario::Hetero => "hetero",
            Scenario::Unlearnable => "unlearnable",
            Scenario::Lazy => "lazy",
        }
    }

    /// Number of sub-skills of this scenario's students.
    pub fn skills(self) -> usize {
        2
    }

    /// Draws one student of this population.
    pub fn sample<R: Rng + ?Sized>(self, rng: &mut R) -> Student {
        let lognormal = |rng: &mut R, s: f64| (s * std_normal(rng)).exp();
        let mut theta = vec![-1.5 + 0.5 * std_normal(rng), -1.5 + 0.5 * std_normal(rng)];
        let mut epsilon = LAZY_EPSILON;
        let eta = match self {
            Scenario::Sym => vec![
                BASE_RATE * lognormal(rng, 0.2),
                BASE_RATE * lognormal(rng, 0.2),
            ],
            Scenario::Asym => vec![0.45 * lognormal(rng, 0.2), 0.12 * lognormal(rng, 0.2)],
            Scenario::Hetero => vec![
                BASE_RATE * lognormal(rng, 0.6),
                BASE_RATE * lognormal(rng, 0.6),
            ],
            Scenario::Unlearnable => {
                theta[1] = -2.5 + 0.3 * std_normal(rng);
                vec![BASE_RATE * lognormal(rng, 0.2), 0.0]
            }
            Scenario::Lazy => {
                epsilon = rng.gen_range(0.0..0.4);
                vec![
                    BASE_RATE * lognormal(rng, 0.2),
                    BASE_RATE * lognormal(rng, 0.2),
                ]
            }
        };
        Student {
            theta,
            eta,
            epsilon,
        }
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Scenario::ALL
            .into_iter()
            .find(|sc| sc.name() == s)
            .ok_or_else(|| {
                format!("unknown scenario {s:?} (known: sym, asym, hetero, unlearnable, lazy)")
            })
    }
}

/// One simulated student: true logits, learning rates and laziness.
#[derive(Debug, Clone, PartialEq)]
pub struct Student {
    /// True logit θ_k of each skill.
    pub theta: Vec<f64>,
    /// Learning rate η_k per practice.
    pub eta: Vec<f64>,
    /// Share ε of η kept under full assistance.
    pub epsilon: f64,
}

impl Student {
    /// True proficiency σ(θ_k) of each skill.
    pub fn proficiency(&self) -> Vec<f64> {
        self.theta.iter().map(|&t| sigmoid(t)).collect()
    }

    /// Evaluation reward with an unseen partner taking a random role: the mean of the P_k.
    pub fn eval_reward(&self) -> f64 {
        let p = self.proficiency();
        p.iter().sum::<f64>() / p.len() as f64
    }

    /// The skill with the largest learning rate (the "truly faster" one).
    pub fn fastest_skill(&self) -> usize {
        let mut best = 0;
        for k in 1..self.eta.len() {
            if self.eta[k] > self.eta[best] {
                best = k;
            }
        }
        best
    }

    /// One partially assistive round on skill k: returns v, then learns k and forgets the others.
    pub fn practise<R: Rng + ?Sized>(&mut self, k: usize, rng: &mut R) -> f64 {
        let v = binomial_ratio(sigmoid(self.theta[k]), rng);
        for j in 0..self.theta.len() {
            if j == k {
                self.theta[j] += self.eta[j] + LEARN_NOISE * std_normal(rng);
            } else {
                self.theta[j] -= FORGETTING;
            }
        }
        v
    }

    /// One fully assistive round (S3): every skill gains only ε·η_k; v is the robot-carried team score
    /// Binomial(5, 0.9)/5 and says nothing about the student.
    pub fn assisted<R: Rng + ?Sized>(&mut self, rng: &mut R) -> f64 {
        let v = binomial_ratio(0.9, rng);
        for j in 0..self.theta.len() {
            self.theta[j] += self.epsilon * self.eta[j] + LEARN_NOISE * std_normal(rng);
        }
        v
    }
}

/// Binomial(M, p)/M with M = TRIALS_PER_OBS.
fn binomial_ratio<R: Rng + ?Sized>(p: f64, rng: &mut R) -> f64 {
    let hits = (0..TRIALS_PER_OBS).filter(|_| rng.gen::<f64>() < p).count();
    hits as f64 / f64::from(TRIALS_PER_OBS)
}
