//! A task-agnostic student-aware teacher (COACH, CoRL 2022, reconstructed; see docs/teaching.md).
//!
//! The student has K sub-skills with proficiency P_k = σ(α_k − β_k); α drifts as a Wiener process
//! (rate λ) and moves by a learned rate γ_k per practice. Each round the task reports one observation
//! v ∈ [0, 1] of the practised skill and asks which skill to practise next.
//!
//! Layout:
//! - `numerics`, `quadrature`, `linalg`: scalar maths, Gauss–Hermite reference, 3×3 solves.
//! - `belief`: priors and the Gaussian belief over (α, γ) that estimators produce.
//! - `map` (estimator A, T-SKIRT-style MAP) and `filter` (estimator B, Laplace–Kalman).
//! - `decision`: the paper's gain, the counterfactual gain and Thompson sampling.
//! - `teacher`: the `Teacher` a task drives (`observe`, `decide`) and its strategies; what the robot
//!   does in a round (practice or a baseline label) is the task's business (`teaching::Curriculum`).
//! - `sim`: abstract simulated students and the offline experiment.
//!
//! Architecture invariant: no I/O, no clocks, no global state; every random choice takes an RNG.

#![warn(missing_docs)]

pub mod belief;
pub mod decision;
pub mod filter;
pub mod linalg;
pub mod map;
pub mod numerics;
pub mod quadrature;
pub mod sim;
pub mod teacher;

pub use belief::{Belief, Priors};
pub use teacher::{Decision, EstimatorKind, Phase, Strategy, Teacher, TeacherConfig, TeacherError};
