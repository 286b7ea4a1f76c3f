//! The whole kitchen teaching loop for one simulated student: the teacher picks a role, the student
//! plays a round beside the robot, v goes back to the teacher, the student learns; after every round
//! the student is evaluated on the whole task beside a partner it never trained with.
//!
//! Streams: the student's parameters, the teacher's draws, the rounds (games and learning) and the
//! evaluation games each have their own seed derived from the student seed, and evaluation game r
//! has the same seed under every teacher, so teachers are compared on common random numbers.

use crate::curriculum::{Curriculum, RobotPlan};
use crate::role::Role;
use crate::round::{natural_seat, run_round, ReferenceCache, TeachingRound, MASTERED_STUDENT};
use crate::student::{KitchenStudent, Practice};
use crate::TeachingError;
use bots::{Agent, AgentRng};
use kitchen::Kitchen;
use rand::{Rng as _, SeedableRng};
use teacher::sim::run::stream_seed;
use teacher::sim::{DecisionTimer, Scenario, StudentRun};
use teacher::{EstimatorKind, Priors, Teacher, TeacherConfig};

/// The evaluation partner that takes a plain role bot of a role drawn at random per game.
pub const RANDOM_ROLE: &str = "random-role";

/// Everything a kitchen session needs besides the student and the teacher.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionConfig {
    /// Initial interleaved practices per role N (adaptive teachers).
    pub init_per_skill: usize,
    /// Rounds after the initial phase H (every teacher gets 2N + H rounds).
    pub rounds: usize,
    /// The teacher's priors.
    pub priors: Priors,
    /// The teacher's estimator.
    pub estimator: EstimatorKind,
    /// Steps per round and per evaluation game.
    pub horizon: usize,
    /// Whether the robot plays the other role's expert (true) or plain role bot in practice rounds.
    pub robot_expert: bool,
    /// The unseen evaluation partner: a `bots` name, or [`RANDOM_ROLE`].
    pub eval_partner: String,
    /// Reference games per denominator (v and the evaluation's normaliser).
    pub reference_seeds: u32,
    /// Evaluate after every round (true) or only before the first and after the last.
    pub eval_every_round: bool,
}

impl Default for SessionConfig {
    fn default() -> Self {
        SessionConfig {
            init_per_skill: 2,
            rounds: 24,
            priors: Priors::default(),
            estimator: EstimatorKind::Filter,
            horizon: 400,
            robot_expert: true,
            eval_partner: "greedy".to_string(),
            reference_seeds: crate::round::REFERENCE_SEEDS,
            eval_every_round: true,
        }
    }
}

impl SessionConfig {
    /// Total rounds 2N + H.
    pub fn total_rounds(&self) -> usize {
        self.init_per_skill * 2 + self.rounds
    }
}

/// One student's session.
#[derive(Clone, Debug, PartialEq)]
pub struct KitchenRun {
    /// In the teacher crate's form: `curve` is the normalised evaluation score (team soups over a
    /// mastered student's with the same partner and seat), before round 1 and after every round (when
    /// evaluation is not every round, the skipped entries repeat the last value); `choices` are
    /// None when the robot did the whole task or acted at random; `fast_skill` is the faster role.
    pub run: StudentRun,
    /// Team soups in each evaluation game (same indexing as `run.curve`).
    pub eval_soups: Vec<f64>,
    /// The observation v of every round.
    pub v: Vec<f64>,
    /// The role observed each round (the nominal one when the robot did the whole task).
    pub observed: Vec<Role>,
    /// The student at the end.
    pub student: KitchenStudent,
}

/// What one evaluation game gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Team soups delivered.
    pub soups: f64,
    /// Soups over the mean of a student who has mastered both roles, with the same partner and
    /// seat ([`MASTERED_STUDENT`]; not clipped).
    pub normalised: f64,
}

/// The student plays the whole task beside the unseen partner for one game seeded `seed` (a role-bot
/// partner takes its role's [`natural_seat`], another partner seat 1).
pub fn evaluate(
    kitchen: &Kitchen,
    cache: &ReferenceCache,
    student: &KitchenStudent,
    cfg: &SessionConfig,
    seed: u64,
) -> Result<Evaluation, TeachingError> {
    let mut rng = AgentRng::seed_from_u64(seed);
    // A role-bot partner sits in its role's natural seat; any other partner in seat 1.
    let (partner, seat) = if cfg.eval_partner == RANDOM_ROLE {
        let role = Role::ALL[rng.gen_range(0..2)];
        (role.bot_name(), 1 - natural_seat(kitchen, role))
    } else {
        (cfg.eval_partner.as_str(), 0)
    };
    let student_agent: Box<dyn Agent> = Box::new(student.full_task_agent(kitchen));
    let partner_agent = crate::round::build_bot(partner, kitchen)?;
    let mut agents = if seat == 0 {
        vec![student_agent, partner_agent]
    } else {
        vec![partner_agent, student_agent]
    };
    let game = crate::round::play(kitchen, &mut agents, cfg.horizon, &mut rng)?;
    let games = crate::Reference {
        agent: MASTERED_STUDENT,
        partner,
        seat,
        horizon: cfg.horizon,
        seeds: cfg.reference_seeds,
    };
    let reference = cache.mean_soups(kitchen, games)?;
    let soups = f64::from(game.soups);
    Ok(Evaluation {
        soups,
        normalised: if reference > 0.0 {
            soups / reference
        } else {
            0.0
        },
    })
}

/// Runs one student (seed `seed` of `scenario`) through a session under `curriculum`; `timer` wraps
/// every decision.
#[allow(clippy::too_many_arguments)]
pub fn run_session<T: DecisionTimer>(
    kitchen: &Kitchen,
    cache: &ReferenceCache,
    scenario: Scenario,
    curriculum: Curriculum,
    cfg: &SessionConfig,
    seed: u64,
    timer: &mut T,
) -> Result<KitchenRun, TeachingError> {
    let mut student = KitchenStudent::sample(
        scenario,
        &mut AgentRng::seed_from_u64(stream_seed(seed, scenario, 0)),
    );
    let mut teacher_rng = AgentRng::seed_from_u64(stream_seed(seed, scenario, 1));
    let mut world = AgentRng::seed_from_u64(stream_seed(seed, scenario, 2));
    let eval_seed = |r: usize| stream_seed(seed, scenario, 1000 + r as u64);
    let mut teacher = Teacher::new(TeacherConfig {
        skills: 2,
        strategy: curriculum.strategy(),
        estimator: cfg.estimator,
        init_per_skill: cfg.init_per_skill,
        priors: cfg.priors,
        role_weights: Vec::new(),
    })?;
    let total = cfg.total_rounds();
    let first = evaluate(kitchen, cache, &student, cfg, eval_seed(0))?;
    let mut curve = vec![first.normalised];
    let mut eval_soups = vec![first.soups];
    let (mut choices, mut v, mut observed) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..total {
        let d = timer.time(|| teacher.decide(&mut teacher_rng));
        let role = Role::from_index(d.skill).ok_or(TeachingError::Teacher(
            teacher::TeacherError::SkillOutOfRange {
                skill: d.skill,
                skills: 2,
            },
        ))?;
        let (agent, practice) = student.plays(kitchen, curriculum.plan(), role);
        let agent: Box<dyn Agent> = agent;
        let spec = match curriculum.plan() {
            RobotPlan::Practice => {
                TeachingRound::partially_assistive(role, cfg.robot_expert, cfg.horizon)
            }
            RobotPlan::FullyAssistive => TeachingRound::with_robot(role, "expert", cfg.horizon),
            RobotPlan::RandomActions => TeachingRound::with_robot(role, "random6", cfg.horizon),
        };
        let spec = TeachingRound {
            reference_seeds: cfg.reference_seeds,
            student_seat: natural_seat(kitchen, role),
            ..spec
        };
        let out = run_round(kitchen, cache, agent, &spec, &mut world)?;
        teacher.observe(d.skill, out.v)?;
        student.learn(practice, &mut world);
        choices.push(matches!(practice, Practice::Role(_)).then_some(d.skill));
        v.push(out.v);
        observed.push(role);
        if cfg.eval_every_round || r + 1 == total {
            let e = evaluate(kitchen, cache, &student, cfg, eval_seed(r + 1))?;
            curve.push(e.normalised);
            eval_soups.push(e.soups);
        } else {
            curve.push(*curve.last().unwrap_or(&0.0));
            eval_soups.push(*eval_soups.last().unwrap_or(&0.0));
        }
    }
    Ok(KitchenRun {
        run: StudentRun {
            curve,
            choices,
            adaptive_start: if curriculum.strategy().is_adaptive() {
                cfg.init_per_skill * 2
            } else {
                0
            },
            fast_skill: student.faster_role().index(),
            mae: None,
        },
        eval_soups,
        v,
        observed,
        student,
    })
}
