//! Simulated kitchen students: a competence per role that grows with practice in that role, shown
//! in play as fewer noisy moves, plus a per-role "insight" (the role expert's strategy: stocking
//! the middle counter and feeding the pot from it; fetching the dish to arrive as the soup
//! finishes) that a student may discover while practising.
//!
//! Competence is σ(θ_k) on the abstract students' logit scale: the populations (rates, start
//! levels, laziness ε) are drawn by [`teacher::sim::Scenario::sample`], so the kitchen world and the
//! abstract world share their scenarios. What differs is the observation: here v comes from playing
//! the kitchen with the robot, not from a binomial draw. Learning happens after the observation.

use crate::role::Role;
use bots::{Agent, AgentRng, TaskBot};
use kitchen::{Action, Item, Kitchen, PotStatus, State, Tile};
use rand::Rng as _;
use teacher::sim::Scenario;

/// Share of steps played at random by a student with competence 0 (falls linearly to 0 at 1).
pub const NOISE_AT_ZERO: f64 = 0.9;
/// Logit lost per round by the role not practised.
pub const FORGETTING: f64 = 0.02;
/// Standard deviation of the per-practice learning noise (logit).
pub const LEARN_NOISE: f64 = 0.05;
/// Mean chance per full practice, at competence 1, of discovering a role's expert strategy.
pub const INSIGHT_RATE: f64 = 0.2;
/// Learning share per role in a round where the robot acts at random and the student does the
/// whole task alone: attention is split between the two roles.
pub const SOLO_SHARE: f64 = 0.5;

/// How the student took part in a round, which decides how much it learns.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Practice {
    /// Partially assistive: the student played this role; it learns it fully, forgets the other.
    Role(Role),
    /// The robot did the whole task: both roles learn ε·η (the lazy-student assumption).
    Assisted,
    /// The robot acted at random: both roles learn [`SOLO_SHARE`]·η.
    Solo,
}

/// One simulated student.
#[derive(Clone, Debug, PartialEq)]
pub struct KitchenStudent {
    /// Competence logit θ_k per role (index = [`Role::index`]).
    pub theta: [f64; 2],
    /// Learning rate η_k per full practice (logit).
    pub eta: [f64; 2],
    /// Share ε of η kept when the robot does the whole task.
    pub epsilon: f64,
    /// Chance scale of discovering each role's expert strategy per full practice.
    pub insight_rate: [f64; 2],
    /// Whether the student has discovered each role's expert strategy.
    pub insight: [bool; 2],
    /// Rounds practised per role (full practices only).
    pub practices: [u32; 2],
}

impl KitchenStudent {
    /// Draws a student of `scenario` (its rates and start levels), plus insight rates.
    pub fn sample(scenario: Scenario, rng: &mut AgentRng) -> KitchenStudent {
        let s = scenario.sample(rng);
        let mut insight_rate = [0.0; 2];
        for r in &mut insight_rate {
            // LogNormal(0, 0.5) around the mean rate.
            *r = INSIGHT_RATE * (0.5 * teacher::numerics::std_normal(rng) - 0.125).exp();
        }
        KitchenStudent {
            theta: [s.theta[0], s.theta[1]],
            eta: [s.eta[0], s.eta[1]],
            epsilon: s.epsilon,
            insight_rate,
            insight: [false; 2],
            practices: [0; 2],
        }
    }

    /// A student with the given logits and rates, no insight yet, ε = 0.2.
    pub fn new(theta: [f64; 2], eta: [f64; 2]) -> KitchenStudent {
        KitchenStudent {
            theta,
            eta,
            epsilon: teacher::sim::student::LAZY_EPSILON,
            insight_rate: [INSIGHT_RATE; 2],
            insight: [false; 2],
            practices: [0; 2],
        }
    }

    /// Competence σ(θ_k) in `role`.
    pub fn competence(&self, role: Role) -> f64 {
        teacher::numerics::sigmoid(self.theta[role.index()])
    }

    /// Chance of a random move per step in `role`.
    pub fn noise(&self, role: Role) -> f64 {
        NOISE_AT_ZERO * (1.0 - self.competence(role))
    }

    /// The role with the larger learning rate (ties: ingredients).
    pub fn faster_role(&self) -> Role {
        if self.eta[1] > self.eta[0] {
            Role::Delivery
        } else {
            Role::Ingredients
        }
    }

    /// The student playing `role` only, as it plays now.
    pub fn role_agent(&self, kitchen: &Kitchen, role: Role) -> RoleStudent {
        RoleStudent::new(kitchen, role, self.insight[role.index()], self.noise(role))
    }

    /// The student playing the whole task, as it plays now.
    pub fn full_task_agent(&self, kitchen: &Kitchen) -> FullTaskStudent {
        FullTaskStudent::new(Role::ALL.map(|r| self.role_agent(kitchen, r)))
    }

    /// How the student plays a teaching round under `plan` when the teacher chose `role`, and what
    /// it then learns from: its role only beside the robot (partially assistive), or the whole task
    /// beside a robot that does everything (fully assistive) or acts at random. One rule for
    /// `run_session` (teach-sim) and the study rehearsal (`coach study simulate`).
    pub fn plays(
        &self,
        kitchen: &Kitchen,
        plan: crate::RobotPlan,
        role: Role,
    ) -> (Box<dyn Agent + Send>, Practice) {
        match plan {
            crate::RobotPlan::Practice => (
                Box::new(self.role_agent(kitchen, role)),
                Practice::Role(role),
            ),
            crate::RobotPlan::FullyAssistive => {
                (Box::new(self.full_task_agent(kitchen)), Practice::Assisted)
            }
            crate::RobotPlan::RandomActions => {
                (Box::new(self.full_task_agent(kitchen)), Practice::Solo)
            }
        }
    }

    /// Learns from a round just played (call after its observation was taken).
    pub fn learn(&mut self, practice: Practice, rng: &mut AgentRng) {
        let share = match practice {
            Practice::Role(r) => {
                let mut s = [0.0; 2];
                s[r.index()] = 1.0;
                s
            }
            Practice::Assisted => [self.epsilon; 2],
            Practice::Solo => [SOLO_SHARE; 2],
        };
        for (k, &share) in share.iter().enumerate() {
            let noise = LEARN_NOISE * teacher::numerics::std_normal(rng);
            if share > 0.0 {
                self.theta[k] += share * self.eta[k] + noise;
            } else {
                self.theta[k] -= FORGETTING;
            }
            // Always draw, so a student's stream does not depend on whether it has the insight.
            let u: f64 = rng.gen();
            let p = share * self.insight_rate[k] * teacher::numerics::sigmoid(self.theta[k]);
            if u < p {
                self.insight[k] = true;
            }
            if share >= 1.0 {
                self.practices[k] += 1;
            }
        }
    }
}

/// A student playing one role: the role bot (its expert once the insight is found), with a random
/// move instead of the bot's on a share `noise` of the steps.
#[derive(Clone, Debug)]
pub struct RoleStudent {
    bot: TaskBot,
    noise: f64,
}

impl RoleStudent {
    /// A student for `role` with or without the role's expert strategy, moving at random on a
    /// share `noise` ∈ [0, 1] of the steps.
    pub fn new(kitchen: &Kitchen, role: Role, insight: bool, noise: f64) -> RoleStudent {
        RoleStudent {
            bot: TaskBot::new(kitchen, role.to_bots(), insight),
            noise: noise.clamp(0.0, 1.0),
        }
    }

    /// The share of random moves.
    pub fn noise(&self) -> f64 {
        self.noise
    }
}

impl Agent for RoleStudent {
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
        // Two draws every step whatever happens, so the stream does not depend on the outcome.
        let u: f64 = rng.gen();
        let random = Action::MOTION[rng.gen_range(0..Action::MOTION.len())];
        let planned = self.bot.act(kitchen, state, me, rng);
        if u < self.noise {
            random
        } else {
            planned
        }
    }

    fn reset(&mut self) {
        self.bot.reset();
    }
}

/// A student playing the whole task with its two role skills: it plays delivery while holding a
/// dish or a soup, or when empty-handed and a soup is cooking or ready that nobody else is fetching
/// a dish for; ingredients otherwise. Each role is played at that role's competence.
#[derive(Clone, Debug)]
pub struct FullTaskStudent {
    roles: [RoleStudent; 2],
}

impl FullTaskStudent {
    /// Combines two role players (index = [`Role::index`]).
    pub fn new(roles: [RoleStudent; 2]) -> FullTaskStudent {
        FullTaskStudent { roles }
    }

    /// A student who has mastered both roles: no noise, both expert strategies.
    pub fn mastered(kitchen: &Kitchen) -> FullTaskStudent {
        FullTaskStudent::new(Role::ALL.map(|r| RoleStudent::new(kitchen, r, true, 0.0)))
    }

    /// Which role the student plays in `state`.
    pub fn current_role(kitchen: &Kitchen, state: &State, me: usize) -> Role {
        match state.players[me].held {
            Some(Item::Dish) | Some(Item::Soup(_)) => return Role::Delivery,
            Some(_) => return Role::Ingredients,
            None => {}
        }
        let soups = kitchen
            .positions(Tile::Pot)
            .iter()
            .filter(|p| {
                matches!(
                    kitchen.pot_status(state, **p),
                    PotStatus::Cooking | PotStatus::Ready
                )
            })
            .count();
        let fetching = state
            .players
            .iter()
            .enumerate()
            .filter(|(i, p)| *i != me && matches!(p.held, Some(Item::Dish) | Some(Item::Soup(_))))
            .count()
            + state
                .objects
                .iter()
                .filter(|o| kitchen.tile(o.pos) == Tile::Counter && matches!(o.item, Item::Dish))
                .count();
        if soups > fetching {
            Role::Delivery
        } else {
            Role::Ingredients
        }
    }
}

impl Agent for FullTaskStudent {
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
        let role = FullTaskStudent::current_role(kitchen, state, me);
        self.roles[role.index()].act(kitchen, state, me, rng)
    }

    fn reset(&mut self) {
        for r in &mut self.roles {
            r.reset();
        }
    }
}
