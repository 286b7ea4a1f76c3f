//! The teacher a task plugs into: K sub-skills, `observe(skill, v)` once per round, `decide(rng)` for
//! the next round. Owns the initial interleaved phase, the per-skill estimators and the strategy.
//!
//! Time is counted in rounds: every `observe` closes a round (the observed skill learns, every skill
//! diffuses by one step). `decide` does not advance time, so asking twice gives the same schedule
//! (up to the randomised strategies' draws).

use crate::belief::{Belief, Priors};
use crate::decision::{argmax_weighted, gain_counterfactual, gain_paper, gain_thompson, Lookahead};
use crate::filter::FilterEstimator;
use crate::map::{MapEstimator, MapOptions};
use rand::Rng;
use std::fmt;
use std::str::FromStr;

/// How the teacher picks the next sub-skill once the initial phase is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// The paper's literal rule: zero-drift model, plug-in P_t, argmax G^paper.
    Paper,
    /// Ablation: G^paper on the drift model (learned learning rates).
    PaperDrift,
    /// Greedy counterfactual gain G^cf with learned learning rates.
    Drift,
    /// Thompson sampling on the learning rates, scored by G^cf (the default).
    Thompson,
    /// Cycle through the skills.
    RoundRobin,
    /// A uniformly random skill every round.
    Random,
}

impl Strategy {
    /// Every strategy, in display order.
    pub const ALL: [Strategy; 6] = [
        Strategy::Thompson,
        Strategy::Drift,
        Strategy::Paper,
        Strategy::PaperDrift,
        Strategy::RoundRobin,
        Strategy::Random,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Paper => "paper",
            Strategy::PaperDrift => "paper-drift",
            Strategy::Drift => "drift",
            Strategy::Thompson => "thompson",
            Strategy::RoundRobin => "round-robin",
            Strategy::Random => "random",
        }
    }

    /// Whether the choice depends on the estimates (and so uses the initial phase).
    pub fn is_adaptive(self) -> bool {
        matches!(
            self,
            Strategy::Paper | Strategy::PaperDrift | Strategy::Drift | Strategy::Thompson
        )
    }

    /// Whether the estimator models a learning rate (false only for the literal paper rule).
    pub fn models_drift(self) -> bool {
        self != Strategy::Paper
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Strategy {
    type Err = TeacherError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Strategy::ALL
            .into_iter()
            .find(|st| st.name() == s)
            .ok_or_else(|| TeacherError::UnknownStrategy(s.to_string()))
    }
}

/// Which estimator produces the beliefs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EstimatorKind {
    /// Estimator A: T-SKIRT-style MAP with anchoring and a Laplace posterior.
    Map,
    /// Estimator B: the Laplace–Kalman filter (default).
    Filter,
}

impl EstimatorKind {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::Map => "map",
            EstimatorKind::Filter => "filter",
        }
    }
}

impl FromStr for EstimatorKind {
    type Err = TeacherError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "map" => Ok(EstimatorKind::Map),
            "filter" => Ok(EstimatorKind::Filter),
            _ => Err(TeacherError::UnknownEstimator(s.to_string())),
        }
    }
}

/// Whether a decision came from the fixed initial schedule or from the strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// The interleaved initial practices (ABAB…).
    Initial,
    /// After the initial phase, chosen by an adaptive strategy.
    Adaptive,
    /// A non-adaptive strategy's fixed schedule (round-robin, random).
    Fixed,
}

/// The teacher's answer for the next round.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The sub-skill (role) the student should practise.
    pub skill: usize,
    /// Current mastery estimates E[P_k], one per skill.
    pub p: Vec<f64>,
    /// Initial schedule or strategy.
    pub phase: Phase,
}

/// Bad input to the teacher.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TeacherError {
    /// Skill index ≥ K.
    #[error("skill {skill} out of range (the teacher has {skills} skills: 0..{skills})")]
    SkillOutOfRange {
        /// The index given.
        skill: usize,
        /// K.
        skills: usize,
    },
    /// v outside [0, 1] or not a number.
    #[error("v = {0} is not in [0, 1]")]
    ValueOutOfRange(f64),
    /// K = 0 or a weight vector of the wrong length.
    #[error("bad teacher configuration: {0}")]
    BadConfig(String),
    /// A strategy name that does not exist.
    #[error(
        "unknown strategy {0:?} (known: thompson, drift, paper, paper-drift, round-robin, random)"
    )]
    UnknownStrategy(String),
    /// An estimator name that does not exist.
    #[error("unknown estimator {0:?} (known: filter, map)")]
    UnknownEstimator(String),
}

/// Everything that defines a teacher.
#[derive(Debug, Clone, PartialEq)]
pub struct TeacherConfig {
    /// Number of sub-skills K ≥ 1.
    pub skills: usize,
    /// Decision strategy.
    pub strategy: Strategy,
    /// Estimator for the beliefs.
    pub estimator: EstimatorKind,
    /// Initial practices per skill N, interleaved (only adaptive strategies use an initial phase).
    pub init_per_skill: usize,
    /// Prior hyperparameters, shared by all skills.
    pub priors: Priors,
    /// Importance w_k of each role in the final evaluation (empty: all 1).
    pub role_weights: Vec<f64>,
}

impl TeacherConfig {
    /// K skills with the given strategy, the filter, N = 2 and default priors.
    pub fn new(skills: usize, strategy: Strategy) -> Self {
        TeacherConfig {
            skills,
            strategy,
            estimator: EstimatorKind::Filter,
            init_per_skill: 2,
            priors: Priors::default(),
            role_weights: Vec::new(),
        }
    }
}

/// One skill's estimator.
#[derive(Debug, Clone)]
enum SkillModel {
    Map(MapEstimator),
    Filter(FilterEstimator),
}

/// A student-aware teacher over K sub-skills.
#[derive(Debug, Clone)]
pub struct Teacher {
    config: TeacherConfig,
    weights: Vec<f64>,
    models: Vec<SkillModel>,
    round: u64,
    lookahead: Lookahead,
}

impl Teacher {
    /// Builds a teacher; rejects K = 0, bad priors and a weight vector of the wrong length.
    pub fn new(config: TeacherConfig) -> Result<Self, TeacherError> {
        if config.skills == 0 {
            return Err(TeacherError::BadConfig(
                "the teacher needs at least one skill".into(),
            ));
        }
        config.priors.validate().map_err(TeacherError::BadConfig)?;
        let weights = if config.role_weights.is_empty() {
            vec![1.0; config.skills]
        } else if config.role_weights.len() == config.skills
            && config
                .role_weights
                .iter()
                .all(|w| w.is_finite() && *w >= 0.0)
        {
            config.role_weights.clone()
        } else {
            return Err(TeacherError::BadConfig(format!(
                "role_weights needs {} finite non-negative entries, got {:?}",
                config.skills, config.role_weights
            )));
        };
        let priors = if config.strategy.models_drift() {
            config.priors
        } else {
            config.priors.without_drift()
        };
        let options = MapOptions {
            drift: config.strategy.models_drift(),
            learn_lambda: true,
        };
        let models = (0..config.skills)
            .map(|_| match config.estimator {
                EstimatorKind::Map => SkillModel::Map(MapEstimator::new(priors, options)),
                EstimatorKind::Filter => SkillModel::Filter(FilterEstimator::new(&priors)),
            })
            .collect();
        let lookahead = Lookahead {
            beta: config.priors.beta,
            ..Lookahead::default()
        };
        Ok(Teacher {
            config,
            weights,
            models,
            round: 0,
            lookahead,
        })
    }

    /// The configuration this teacher was built from.
    pub fn config(&self) -> &TeacherConfig {
        &self.config
    }

    /// Rounds observed so far.
    pub fn round(&self) -> u64 {
        self.round
    }

    /// Whether the next decision is still in the initial interleaved phase.
    pub fn in_initial_phase(&self) -> bool {
        self.config.strategy.is_adaptive()
            && self.round < (self.config.init_per_skill * self.config.skills) as u64
    }

    /// Records that the student practised `skill` this round with outcome v ∈ [0, 1]; closes the round.
    pub fn observe(&mut self, skill: usize, v: f64) -> Result<(), TeacherError> {
        let k = self.config.skills;
        if skill >= k {
            return Err(TeacherError::SkillOutOfRange { skill, skills: k });
        }
        if !(0.0..=1.0).contains(&v) {
            return Err(TeacherError::ValueOutOfRange(v));
        }
        let w = self.config.priors.weight;
        let t = self.round as f64;
        match &mut self.models[skill] {
            SkillModel::Map(m) => m.observe(t, v, w),
            SkillModel::Filter(f) => {
                f.observe(v, w);
                f.learn();
            }
        }
        for model in &mut self.models {
            if let SkillModel::Filter(f) = model {
                f.diffuse(self.lookahead.dt);
            }
        }
        self.round += 1;
        Ok(())
    }

    /// Current beliefs over (α, γ), one per skill (refits the MAP estimator where data changed).
    pub fn beliefs(&mut self) -> Vec<Belief> {
        let now = self.round as f64;
        self.models
            .iter_mut()
            .map(|m| match m {
                SkillModel::Map(m) => m.belief(now),
                SkillModel::Filter(f) => f.belief(),
            })
            .collect()
    }

    /// Current mastery estimates E[P_k].
    pub fn estimates(&mut self) -> Vec<f64> {
        let beta = self.lookahead.beta;
        self.beliefs().iter().map(|b| b.proficiency(beta)).collect()
    }

    /// Chooses the skill for the next round (fit plus look-ahead); does not advance time.
    pub fn decide<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Decision {
        let beliefs = self.beliefs();
        let la = self.lookahead;
        let k = self.config.skills;
        let p = beliefs.iter().map(|b| b.proficiency(la.beta)).collect();
        let strategy = self.config.strategy;
        if self.in_initial_phase() {
            let skill = (self.round % k as u64) as usize;
            return Decision {
                skill,
                p,
                phase: Phase::Initial,
            };
        }
        let skill = match strategy {
            Strategy::Paper | Strategy::PaperDrift => {
                let g: Vec<f64> = beliefs.iter().map(|b| gain_paper(b, &la)).collect();
                argmax_weighted(&g, &self.weights)
            }
            Strategy::Drift => {
                let g: Vec<f64> = beliefs
                    .iter()
                    .map(|b| gain_counterfactual(b, &la))
                    .collect();
                argmax_weighted(&g, &self.weights)
            }
            Strategy::Thompson => {
                let g: Vec<f64> = beliefs.iter().map(|b| gain_thompson(b, &la, rng)).collect();
                argmax_weighted(&g, &self.weights)
            }
            Strategy::Random => rng.gen_range(0..k),
            Strategy::RoundRobin => (self.round % k as u64) as usize,
        };
        Decision {
            skill,
            p,
            phase: if strategy.is_adaptive() {
                Phase::Adaptive
            } else {
                Phase::Fixed
            },
        }
    }
}
