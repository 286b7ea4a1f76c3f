//! Motion planning and scripted players for the kitchen.
//!
//! An [`Agent`] sees the whole [`State`] and its own player index and returns one [`Action`]; every
//! random choice it makes is drawn from the seeded [`AgentRng`] it is handed, so the same seed gives the
//! same game. Nothing here does I/O or reads a clock.
//!
//! Layout of the crate:
//! - [`planner`] (re-exported from its own crate): the reference's single-agent motion planner
//!   (kitchen-rules.md 4.1).
//! - [`simple`]: `stay`, `random` (five motion actions), `random6` (all six), [`FixedPlan`].
//! - [`greedy`]: the reference's `GreedyHumanModel` (4.3), checked action by action against the
//!   reference's recorded greedy episodes (`tests/it/greedy_oracle.rs`).
//! - [`task`]: our own bots that also use counters (pass items across, pick items up): the role bots
//!   `ingredients` and `delivery`, their experts, and the full-task `expert`.
//! - [`episode`]: the episode runner everyone reuses ([`run_episode`], [`play_episode`]).
//! - [`factory`]: building agents by name ([`build`], [`NAMES`]) and reading fixed plans
//!   ([`parse_plan`]).
//! - `onnx` (the default feature `onnx`): learned partners, ONNX policies built from the model's
//!   bytes (`OnnxPolicy`, `OnnxAgent`, tract underneath); [`resolve`]: [`build_with`] builds
//!   `plan:FILE` and `onnx:PATH` names from bytes a [`Resources`] reads (the shell does the I/O).
//!   Without the feature there is no tract in the build, and an `onnx:` name is refused
//!   ([`BotError::Policy`]); the study file's parser builds that way.
//! - [`pyorder`]: CPython set order, needed for one of the reference's tie-breaks.
//! - [`backoff`]: stepping aside when another chef blocks the way (used by `greedy` and every task
//!   bot; `random` and `stay` do not plan, so they neither press on purpose nor back off).
//!
//! **Invariants:** pure (no I/O, no clocks, no global state); deterministic given the seed: the
//! runner hands one RNG to the agents in player order every step. Bots never panic on a valid state
//! of the kitchen they were built for. No robot deadlocks against a pressing human in a one-tile
//! passage (`tests/it/passage.rs`, `robots_get_past_a_pressing_human`).

#![warn(missing_docs)]

pub mod backoff;
pub mod episode;
pub mod factory;
pub mod greedy;
#[cfg(feature = "onnx")]
pub mod onnx;
pub mod pyorder;
pub mod resolve;
pub mod simple;
pub mod task;

pub use episode::{play_episode, run_episode, EpisodeTotals};
pub use factory::{build, parse_plan, BotError, NAMES};
pub use greedy::{Greedy, GreedyOptions, GreedyShared};
#[cfg(feature = "onnx")]
pub use onnx::{OnnxAgent, OnnxPolicy};
pub use planner::{self, MotionPlanner, NodeId, Plan};
pub use resolve::{build_many, build_with, Cached, FileReader, NoFiles, PlannerKind, Resources};
pub use simple::{FixedPlan, RandomAgent, Stay};
pub use task::{TaskBot, TaskRole};

use kitchen::{Action, Kitchen, State};

/// The RNG every agent draws from: portable and stable across platforms and versions. Named so it
/// does not shadow the `rand::Rng` trait its users also import.
pub type AgentRng = rand_chacha::ChaCha8Rng;

/// A scripted player.
pub trait Agent: Send {
    /// The action of player `me` in `state`.
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action;

    /// Forgets per-episode memory (plans in progress, the last seen state).
    fn reset(&mut self) {}

    /// Why the last [`act`](Agent::act) fell back to STAY, if it did (only learned agents fail).
    fn take_failure(&mut self) -> Option<String> {
        None
    }

    /// Whether a decision is cheap enough to make on a latency-bound path such as a server's tick
    /// (the built-in agents decide in about a microsecond); a learned policy says it is not.
    fn cheap(&self) -> bool {
        true
    }
}
