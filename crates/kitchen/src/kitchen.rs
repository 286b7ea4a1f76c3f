//! The engine: a layout compiled into lookup tables, and the step function.
//!
//! SKELETON (interface fixed by the lead; bodies are filled in by the kitchen work).

use crate::events::EventSet;
use crate::geom::{Action, Pos};
use crate::layout::Layout;
use crate::state::{Soup, State};
use crate::tile::Tile;

/// Most players a kitchen supports (the reference allows 1 to 9).
pub const MAX_PLAYERS: usize = 9;

/// What one step produced, per agent. Reused across steps so stepping never allocates.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StepInfo {
    /// Sparse (delivery) reward by agent; only the first `num_players` entries are used.
    pub sparse: [f64; MAX_PLAYERS],
    /// Shaped reward by agent.
    pub shaped: [f64; MAX_PLAYERS],
    /// Events by agent.
    pub events: [EventSet; MAX_PLAYERS],
}

/// The state of one pot, as the reference's `get_pot_states` classifies it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum PotStatus {
    /// No soup.
    Empty,
    /// An idle soup with this many ingredients.
    Idle(u8),
    /// Cooking, not ready.
    Cooking,
    /// Ready to pick up with a dish.
    Ready,
}

/// A layout compiled for fast stepping.
#[derive(Clone, Debug)]
pub struct Kitchen {
    layout: Layout,
}

impl Kitchen {
    /// Compiles a layout; fails if its `start_state` is not a valid state for it.
    pub fn new(layout: Layout) -> Result<Kitchen, crate::Error> {
        let _ = layout;
        todo!()
    }

    /// The layout this kitchen was built from.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Number of players.
    pub fn num_players(&self) -> usize {
        self.layout.start_positions.len()
    }

    /// The tile at `p`.
    pub fn tile(&self, p: Pos) -> Tile {
        self.layout.tile(p)
    }

    /// Cells holding tile `t`, in row-major order.
    pub fn positions(&self, t: Tile) -> &[Pos] {
        let _ = t;
        todo!()
    }

    /// The standard start state (or the layout's own `start_state`).
    pub fn start_state(&self) -> State {
        todo!()
    }

    /// Advances `state` by one joint action in place, writing rewards and events to `info`.
    /// `joint.len()` must equal the number of players.
    pub fn step(&self, state: &mut State, joint: &[Action], info: &mut StepInfo) {
        let _ = (state, joint, info);
        todo!()
    }

    /// The status of the pot at `pot` in `state`.
    pub fn pot_status(&self, state: &State, pot: Pos) -> PotStatus {
        let _ = (state, pot);
        todo!()
    }

    /// The cook time of a soup (its recipe's time; 0-ingredient soups never cook).
    pub fn cook_time(&self, soup: &Soup) -> u32 {
        self.layout.recipes.time(soup.recipe())
    }
}
