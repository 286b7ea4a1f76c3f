//! Motion planning and scripted players for the kitchen.
//!
//! An [`Agent`] sees the whole [`State`] and its own player index and returns one [`Action`]; every
//! random choice it makes is drawn from the seeded [`Rng`] it is handed, so the same seed gives the
//! same game. Nothing here does I/O or reads a clock.
//!
//! Layout of the crate:
//! - [`planner`]: the reference's single-agent motion planner (all-pairs BFS over (cell, orientation)).
//! - [`simple`]: stay, random and fixed-plan agents.
//! - [`greedy`]: the reference's `GreedyHumanModel`.
//! - [`task`]: our own bots that also use counters: the role bots (`ingredients`, `delivery`), their
//!   experts, and the full-task `expert`.
//! - [`episode`]: the episode runner everyone reuses.
//! - [`factory`]: building agents by name ([`build`], [`NAMES`]) and reading fixed plans
//!   ([`parse_plan`]).
//! - [`pyorder`]: CPython set order, needed for one of the reference's tie-breaks.

pub mod episode;
pub mod factory;
pub mod greedy;
pub mod planner;
pub mod pyorder;
pub mod simple;
pub mod task;

pub use episode::{run_episode, EpisodeTotals};
pub use factory::{build, parse_plan, BotError, NAMES};
pub use greedy::{Greedy, GreedyOptions};
pub use planner::{MotionPlanner, NodeId, Plan};
pub use simple::{FixedPlan, RandomAgent, Stay};
pub use task::{Role, TaskBot};

use kitchen::{Action, Kitchen, State};

/// The RNG every agent draws from: portable and stable across platforms and versions.
pub type Rng = rand_chacha::ChaCha8Rng;

/// A scripted player.
pub trait Agent: Send {
    /// The action of player `me` in `state`.
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut Rng) -> Action;

    /// Forgets per-episode memory (plans in progress, the last seen state).
    fn reset(&mut self) {}
}
