//! What a teaching condition does each round. A teacher strategy picks the role the student
//! practises while the robot takes the other one; the paper's two baselines instead give the robot
//! the whole task (fully assistive) or make it act at random. The baselines are facts about the
//! cooperative task, not rules for picking skills, so they live here and the task-agnostic
//! `teacher` crate knows only its six strategies.

use std::fmt;
use std::str::FromStr;
use teacher::Strategy;

/// A condition's rule for the rounds: a teacher strategy, or one of the paper's two baselines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Curriculum {
    /// The student practises the role the teacher's strategy picks; the robot takes the other.
    Teach(Strategy),
    /// Baseline: the robot does the whole task every round (roles are cycled nominally).
    FullyAssistive,
    /// Baseline: the robot acts at random every round (roles are cycled nominally).
    RandomActions,
}

/// What the robot is asked to do in one round.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotPlan {
    /// Partially assistive: the student does the chosen role, the robot the other.
    Practice,
    /// The robot does the whole task.
    FullyAssistive,
    /// The robot acts at random.
    RandomActions,
}

impl RobotPlan {
    /// The name the study's records and exports use.
    pub fn name(self) -> &'static str {
        match self {
            RobotPlan::Practice => "practice",
            RobotPlan::FullyAssistive => "fully-assistive",
            RobotPlan::RandomActions => "random-actions",
        }
    }
}

impl Curriculum {
    /// Every curriculum, in display order: the teacher's strategies, then the two baselines.
    pub fn all() -> impl Iterator<Item = Curriculum> {
        Strategy::ALL
            .into_iter()
            .map(Curriculum::Teach)
            .chain([Curriculum::FullyAssistive, Curriculum::RandomActions])
    }

    /// The name in study files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Curriculum::Teach(s) => s.name(),
            Curriculum::FullyAssistive => RobotPlan::FullyAssistive.name(),
            Curriculum::RandomActions => RobotPlan::RandomActions.name(),
        }
    }

    /// The strategy that drives the teacher: its own, or round-robin for the baselines (whose role
    /// is nominal, so the estimates still see every role in turn).
    pub fn strategy(self) -> Strategy {
        match self {
            Curriculum::Teach(s) => s,
            Curriculum::FullyAssistive | Curriculum::RandomActions => Strategy::RoundRobin,
        }
    }

    /// What the robot does in every round of this curriculum.
    pub fn plan(self) -> RobotPlan {
        match self {
            Curriculum::Teach(_) => RobotPlan::Practice,
            Curriculum::FullyAssistive => RobotPlan::FullyAssistive,
            Curriculum::RandomActions => RobotPlan::RandomActions,
        }
    }
}

impl fmt::Display for Curriculum {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is neither a teacher strategy nor a baseline.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown teacher {0:?}; use one of {names}", names = Curriculum::all().map(|c| c.name()).collect::<Vec<_>>().join(", "))]
pub struct UnknownCurriculum(pub String);

impl FromStr for Curriculum {
    type Err = UnknownCurriculum;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Curriculum::all()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownCurriculum(s.to_string()))
    }
}
