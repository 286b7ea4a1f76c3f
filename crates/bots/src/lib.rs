//! SKELETON (interface fixed by the lead; the bots work replaces this file's docs and fills it in).
//!
//! Agents see the state and their own index and return an action; randomness comes from the seeded
//! RNG they are given, so the same seed gives the same game.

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
