//! The kitchen teaching loop (COACH's partially assistive teaching, reconstructed; see
//! docs/teaching.md, "Kitchen students").
//!
//! A round assigns the student one role and gives the robot the other role's bot; the round's
//! observation v is the student's output in its role over what the role's expert achieves beside
//! the same robot. The task-agnostic teacher (crate `teacher`) turns the v's into the next role.
//!
//! Layout:
//! - [`curriculum`]: a condition's rule for the rounds: a teacher strategy or one of the paper's
//!   two baselines (fully assistive, random actions), and what the robot does under it.
//! - [`role`]: the two roles and how output is counted from per-agent events ([`role_output`],
//!   which the study server reuses on logged games).
//! - [`round`]: one round ([`run_round`]), v ([`observation_v`]) and the cached reference games.
//! - [`student`]: simulated kitchen students whose competence per role grows with practice.
//! - [`session`]: the whole loop for one student and one teacher, with the unseen-partner evaluation.
//! - [`experiment`]: the offline experiment of `coach teach-sim` (every teacher, scenario and seeded
//!   student; the abstract and the kitchen world), its tables, JSON, CSV and figure. The shell runs
//!   the sessions, times the decisions and writes the files.
//!
//! Invariant: pure (no I/O, no clocks); every random choice draws from a seeded [`bots::AgentRng`].

pub mod curriculum;
pub mod experiment;
pub mod role;
pub mod round;
pub mod session;
pub mod student;

pub use curriculum::{Curriculum, RobotPlan, UnknownCurriculum};
pub use role::{role_output, Role};
pub use round::{
    natural_seat, observation_v, partner_for, play, run_round, GameTotals, Reference,
    ReferenceCache, RoundOutcome, TeachingRound, MASTERED_STUDENT, REFERENCE_SEEDS,
};
pub use session::{evaluate, run_session, Evaluation, KitchenRun, SessionConfig, RANDOM_ROLE};
pub use student::{FullTaskStudent, KitchenStudent, Practice, RoleStudent};

/// Why a round or a session could not run.
#[derive(Debug, thiserror::Error)]
pub enum TeachingError {
    /// A bot name `bots::build` does not know or cannot build.
    #[error("robot or reference bot `{name}`: {why}")]
    Bot {
        /// The name given.
        name: String,
        /// The bots crate's reason.
        why: String,
    },
    /// The kitchen does not have the number of players the round needs.
    #[error("layout `{layout}` has {players} players, the round needs {agents}")]
    Players {
        /// The layout's name.
        layout: String,
        /// Its number of players.
        players: usize,
        /// The number the round needs.
        agents: usize,
    },
    /// The student's seat is not 0 or 1.
    #[error("student seat {0} out of range (a teaching round has seats 0 and 1)")]
    Seat(usize),
    /// A round of zero steps.
    #[error("a teaching round needs a horizon of at least one step")]
    Horizon,
    /// The teacher rejected a configuration or an observation.
    #[error("teacher")]
    Teacher(#[from] teacher::TeacherError),
}
