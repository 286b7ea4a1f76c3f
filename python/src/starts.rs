//! Random start states (the reference's `start_state_fn` idea): the layout's start state with every
//! player moved to a distinct floor cell, facing a random way, drawn from a seeded RNG.

use bots::AgentRng;
use kitchen::{Direction, Kitchen, State, Tile};
use rand::Rng as _;

/// How a game starts.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Start {
    /// The layout's start state.
    Fixed,
    /// Players on distinct random floor cells, random facings; objects and orders as the layout's.
    RandomPositions,
}

impl Start {
    /// Reads `"fixed"` or `"random"`.
    pub fn parse(name: &str) -> Result<Start, String> {
        match name {
            "fixed" => Ok(Start::Fixed),
            "random" => Ok(Start::RandomPositions),
            other => Err(format!(
                "start: {other:?} (expected \"fixed\" or \"random\")"
            )),
        }
    }
}

/// Resets `state` to `start` of `engine`, drawing from `rng` for a random start.
pub fn reset(engine: &Kitchen, state: &mut State, start: Start, rng: &mut AgentRng) {
    engine.reset(state);
    if start == Start::Fixed {
        return;
    }
    let floor = engine.positions(Tile::Floor);
    if floor.len() < state.players.len() {
        return;
    }
    let n = state.players.len();
    for i in 0..n {
        // Rejection sampling over the floor cells: at most a handful of players, so it ends fast.
        let pos = loop {
            let p = floor[rng.gen_range(0..floor.len())];
            if state.players[..i].iter().all(|q| q.pos != p) {
                break p;
            }
        };
        state.players[i].pos = pos;
        state.players[i].facing = Direction::ALL[rng.gen_range(0..4)];
    }
}
