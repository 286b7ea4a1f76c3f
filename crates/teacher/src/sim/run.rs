//! Runs one simulated student through a whole teaching session with one teacher, recording what the
//! metrics need. Students, their noise and the teacher's draws come from separate seeded streams, so
//! every teacher meets exactly the same students (common random numbers).

use super::student::{Scenario, Student};
use crate::belief::Priors;
use crate::numerics::sigmoid;
use crate::teacher::{EstimatorKind, Strategy, Teacher, TeacherConfig, TeacherError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::fmt;
use std::str::FromStr;

/// A teacher in the simulation: a real strategy with an estimator, the fully-assistive baseline, or
/// the oracle reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimTeacher {
    /// A crate strategy with the given estimator.
    Policy(Strategy, EstimatorKind),
    /// The paper's fully-assistive baseline: the robot does the whole task every round, so the student
    /// only watches (skills are cycled round-robin for the estimator, which still observes).
    FullyAssistive(EstimatorKind),
    /// Greedy on the true one-step gain with forgetting (knows the student; an upper reference, myopic).
    Oracle,
}

impl SimTeacher {
    /// Display name: the strategy, with `:map` when it uses estimator A; `oracle`.
    pub fn name(&self) -> String {
        match self {
            SimTeacher::Policy(s, EstimatorKind::Filter) => s.name().to_string(),
            SimTeacher::Policy(s, e) => format!("{}:{}", s.name(), e.name()),
            SimTeacher::FullyAssistive(EstimatorKind::Filter) => FULLY_ASSISTIVE.to_string(),
            SimTeacher::FullyAssistive(e) => format!("{FULLY_ASSISTIVE}:{}", e.name()),
            SimTeacher::Oracle => "oracle".to_string(),
        }
    }
}

impl fmt::Display for SimTeacher {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for SimTeacher {
    type Err = TeacherError;
    /// `oracle`, or a strategy name or `fully-assistive`, optionally followed by `:filter` or `:map`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "oracle" {
            return Ok(SimTeacher::Oracle);
        }
        let (name, est) = match s.split_once(':') {
            Some((n, e)) => (n, e.parse()?),
            None => (s, EstimatorKind::Filter),
        };
        match name {
            FULLY_ASSISTIVE => Ok(SimTeacher::FullyAssistive(est)),
            "random-actions" => Err(TeacherError::BadConfig(
                "random-actions has no abstract-world model (a robot acting at random is a kitchen \
                 notion); use it with the kitchen teaching loop"
                    .into(),
            )),
            _ => Ok(SimTeacher::Policy(name.parse()?, est)),
        }
    }
}

/// The fully-assistive baseline's name, as in the kitchen's `teaching::Curriculum`.
const FULLY_ASSISTIVE: &str = "fully-assistive";

/// Session shape and the teacher's priors.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Initial interleaved practices per skill N.
    pub init_per_skill: usize,
    /// Adaptive rounds H after the initial phase (every teacher gets N·K + H rounds in all).
    pub rounds: usize,
    /// Priors given to the learned teachers.
    pub priors: Priors,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            init_per_skill: 2,
            rounds: 24,
            priors: Priors::default(),
        }
    }
}

impl SimConfig {
    /// Total rounds N·K + H.
    pub fn total_rounds(&self, skills: usize) -> usize {
        self.init_per_skill * skills + self.rounds
    }
}

/// Wraps each `decide` call so the caller can time it (the crate itself has no clock).
pub trait DecisionTimer {
    /// Runs `f`, measuring it however the implementor likes.
    fn time<T, F: FnOnce() -> T>(&mut self, f: F) -> T;
}

/// A timer that measures nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoTimer;

impl DecisionTimer for NoTimer {
    fn time<T, F: FnOnce() -> T>(&mut self, f: F) -> T {
        f()
    }
}

/// What one student's session produced.
#[derive(Debug, Clone, PartialEq)]
pub struct StudentRun {
    /// Evaluation reward ½(P₁+P₂) before round 1 (index 0) and after every round.
    pub curve: Vec<f64>,
    /// Skill practised each round (None when the robot did the whole task).
    pub choices: Vec<Option<usize>>,
    /// Index of the first round after the initial phase.
    pub adaptive_start: usize,
    /// The student's truly faster skill.
    pub fast_skill: usize,
    /// Mean |P̂ − P| over rounds and skills at decision time (None for the oracle).
    pub mae: Option<f64>,
}

/// Mixes a seed with a scenario and a stream index into an independent ChaCha seed.
pub fn stream_seed(seed: u64, scenario: Scenario, stream: u64) -> u64 {
    // SplitMix64 finaliser over a simple combination: adjacent seeds give unrelated streams.
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((scenario as u64 + 1) << 40)
        .wrapping_add(stream);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The student with seed `seed` in `scenario` (the same for every teacher).
pub fn student_for(scenario: Scenario, seed: u64) -> (Student, ChaCha8Rng) {
    let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(seed, scenario, 0));
    let student = scenario.sample(&mut rng);
    (student, rng)
}

/// Runs one student's session with one teacher; `timer` wraps every decision.
pub fn run_student<T: DecisionTimer>(
    scenario: Scenario,
    who: SimTeacher,
    cfg: &SimConfig,
    seed: u64,
    timer: &mut T,
) -> Result<StudentRun, TeacherError> {
    let (mut student, mut world) = student_for(scenario, seed);
    let mut teacher_rng = ChaCha8Rng::seed_from_u64(stream_seed(seed, scenario, 1));
    let k = scenario.skills();
    let total = cfg.total_rounds(k);
    let (strategy, estimator) = match who {
        SimTeacher::Policy(strategy, estimator) => (Some(strategy), estimator),
        SimTeacher::FullyAssistive(estimator) => (Some(Strategy::RoundRobin), estimator),
        SimTeacher::Oracle => (None, EstimatorKind::Filter),
    };
    let assisted = matches!(who, SimTeacher::FullyAssistive(_));
    let mut teacher = match strategy {
        Some(strategy) => Some(Teacher::new(TeacherConfig {
            skills: k,
            strategy,
            estimator,
            init_per_skill: cfg.init_per_skill,
            priors: cfg.priors,
            role_weights: Vec::new(),
        })?),
        None => None,
    };
    let mut curve = Vec::with_capacity(total + 1);
    curve.push(student.eval_reward());
    let mut choices = Vec::with_capacity(total);
    let mut err_sum = 0.0;
    for r in 0..total {
        let skill = match &mut teacher {
            Some(t) => {
                let d = timer.time(|| t.decide(&mut teacher_rng));
                let truth = student.proficiency();
                err_sum +=
                    d.p.iter()
                        .zip(&truth)
                        .map(|(a, b)| (a - b).abs())
                        .sum::<f64>()
                        / k as f64;
                d.skill
            }
            None => {
                // The oracle's initial phase is the same interleaved schedule, so totals match.
                if r < cfg.init_per_skill * k {
                    r % k
                } else {
                    oracle_choice(&student)
                }
            }
        };
        let v = if assisted {
            choices.push(None);
            student.assisted(&mut world)
        } else {
            choices.push(Some(skill));
            student.practise(skill, &mut world)
        };
        if let Some(t) = &mut teacher {
            t.observe(skill, v)?;
        }
        curve.push(student.eval_reward());
    }
    Ok(StudentRun {
        curve,
        choices,
        adaptive_start: cfg.init_per_skill * k,
        fast_skill: student.fastest_skill(),
        mae: teacher.as_ref().map(|_| err_sum / total as f64),
    })
}

/// The skill whose practice maximises the expected sum of proficiencies next round (noise-free).
fn oracle_choice(s: &Student) -> usize {
    let k = s.theta.len();
    let mut best = 0;
    let mut best_val = f64::NEG_INFINITY;
    for c in 0..k {
        let val: f64 = (0..k)
            .map(|j| {
                let th = if j == c {
                    s.theta[j] + s.eta[j]
                } else {
                    s.theta[j] - super::student::FORGETTING
                };
                sigmoid(th)
            })
            .sum();
        if val > best_val {
            best = c;
            best_val = val;
        }
    }
    best
}
