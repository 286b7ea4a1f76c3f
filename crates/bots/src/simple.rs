//! The reference's trivial agents: stay, uniform random, and a fixed plan.

use crate::{Agent, AgentRng};
use kitchen::{Action, Kitchen, State};
use rand::Rng as _;

/// Always STAY (the reference's `StayAgent`).
#[derive(Clone, Debug, Default)]
pub struct Stay;

impl Agent for Stay {
    fn act(&mut self, _: &Kitchen, _: &State, _: usize, _: &mut AgentRng) -> Action {
        Action::Stay
    }
}

/// Uniform over the five motion actions, or over all six (the reference's `RandomAgent`).
#[derive(Clone, Debug)]
pub struct RandomAgent {
    all_actions: bool,
}

impl RandomAgent {
    /// `all_actions = false`: N, S, E, W, STAY; `true`: INTERACT too. One draw per call.
    pub fn new(all_actions: bool) -> RandomAgent {
        RandomAgent { all_actions }
    }
}

impl Agent for RandomAgent {
    fn act(&mut self, _: &Kitchen, _: &State, _: usize, rng: &mut AgentRng) -> Action {
        if self.all_actions {
            Action::ALL[rng.gen_range(0..6)]
        } else {
            Action::MOTION[rng.gen_range(0..5)]
        }
    }
}

/// Plays a list of actions, then STAY forever; `reset` rewinds (the reference's `FixedPlanAgent`).
#[derive(Clone, Debug)]
pub struct FixedPlan {
    plan: Vec<Action>,
    next: usize,
}

impl FixedPlan {
    /// A fixed plan starting at its first action.
    pub fn new(plan: Vec<Action>) -> FixedPlan {
        FixedPlan { plan, next: 0 }
    }
}

impl Agent for FixedPlan {
    fn act(&mut self, _: &Kitchen, _: &State, _: usize, _: &mut AgentRng) -> Action {
        match self.plan.get(self.next) {
            Some(a) => {
                self.next += 1;
                *a
            }
            None => Action::Stay,
        }
    }

    fn reset(&mut self) {
        self.next = 0;
    }
}
