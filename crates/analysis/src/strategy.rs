//! The paper's efficient strategy, found from a game's states: stocking the middle counter with
//! onions and feeding the pot from it. Definitions (issue 20), for player h, with `frames[t]` the
//! state before step t and `frames[t + 1]` the state after it:
//!
//! - a *staging* at t: h holds an onion at t and nothing at t + 1, and the counter h faces was
//!   empty at t and holds an onion at t + 1;
//! - a *counter pickup* at t: h holds nothing at t and faces a counter holding an onion; at t + 1
//!   h holds an onion and that counter is empty;
//! - a *staged potting*: a `potting_onion` event of h whose onion's last pickup was a counter
//!   pickup (any other way of coming to hold an onion is a dispenser pickup);
//! - the game *uses the strategy* with at least [`MIN_STAGINGS`] stagings and at least
//!   [`MIN_STAGED_POTTINGS`] staged pottings.

use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Stagings a game needs to count as using the strategy.
pub const MIN_STAGINGS: u32 = 2;
/// Staged pottings a game needs to count as using the strategy.
pub const MIN_STAGED_POTTINGS: u32 = 2;

/// A grid cell (x, y).
pub type Cell = (i64, i64);

/// What a chef holds, as far as the strategy cares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Held {
    /// Empty hands.
    Nothing,
    /// An onion.
    Onion,
    /// A dish, a soup, a tomato...
    Other,
}

/// One chef in one state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Chef {
    /// The cell it stands on.
    pub position: Cell,
    /// The direction it faces (dx, dy).
    pub orientation: Cell,
    /// What it holds.
    pub held: Held,
}

impl Chef {
    /// The cell it faces.
    pub fn facing(&self) -> Cell {
        (
            self.position.0 + self.orientation.0,
            self.position.1 + self.orientation.1,
        )
    }
}

/// One state of a game, reduced to what the strategy reads.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Frame {
    /// The chefs, by player index.
    pub chefs: Vec<Chef>,
    /// The counter cells holding an onion.
    pub onions: BTreeSet<Cell>,
}

/// What player h did with the counters in one game.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StrategyCount {
    /// Onions put down on an empty counter.
    pub stagings: u32,
    /// Onions taken from a counter.
    pub counter_pickups: u32,
    /// Onions potted whose last pickup was from a counter.
    pub staged_pottings: u32,
}

impl StrategyCount {
    /// Whether the game uses the strategy (≥ 2 stagings and ≥ 2 staged pottings).
    pub fn uses_strategy(&self) -> bool {
        self.stagings >= MIN_STAGINGS && self.staged_pottings >= MIN_STAGED_POTTINGS
    }
}

/// Counts player `h`'s stagings, counter pickups and staged pottings. `frames` holds the states
/// 0..=T, `potting[t]` whether h had a `potting_onion` event in step t (t < T), and `counters`
/// the layout's counter cells. A frame without player h ends the count there.
pub fn count(
    frames: &[Frame],
    potting: &[bool],
    h: usize,
    counters: &BTreeSet<Cell>,
) -> StrategyCount {
    let mut c = StrategyCount::default();
    let mut last_from_counter = false;
    for t in 0..frames.len().saturating_sub(1) {
        let (now, next) = (&frames[t], &frames[t + 1]);
        let (Some(a), Some(b)) = (now.chefs.get(h), next.chefs.get(h)) else {
            break;
        };
        let faced = a.facing();
        let is_counter = counters.contains(&faced);
        if potting.get(t).copied().unwrap_or(false) && last_from_counter {
            c.staged_pottings += 1;
        }
        let staging = a.held == Held::Onion
            && b.held == Held::Nothing
            && is_counter
            && !now.onions.contains(&faced)
            && next.onions.contains(&faced);
        if staging {
            c.stagings += 1;
        }
        if a.held != Held::Onion && b.held == Held::Onion {
            let pickup = a.held == Held::Nothing
                && is_counter
                && now.onions.contains(&faced)
                && !next.onions.contains(&faced);
            if pickup {
                c.counter_pickups += 1;
            }
            last_from_counter = pickup;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(pos: Cell, held: Held, onions: &[Cell]) -> Frame {
        Frame {
            chefs: vec![Chef {
                position: pos,
                orientation: (0, -1),
                held,
            }],
            onions: onions.iter().copied().collect(),
        }
    }

    #[test]
    fn stage_pick_up_and_pot_twice_is_the_strategy() {
        let counters: BTreeSet<Cell> = [(2, 0)].into_iter().collect();
        let mut frames = Vec::new();
        let mut potting = Vec::new();
        for _ in 0..2 {
            // holding an onion at (2,1) facing the counter (2,0): put it down
            frames.push(frame((2, 1), Held::Onion, &[]));
            potting.push(false);
            // empty hands, onion on the counter: pick it up
            frames.push(frame((2, 1), Held::Nothing, &[(2, 0)]));
            potting.push(false);
            // holding it: pot it
            frames.push(frame((2, 1), Held::Onion, &[]));
            potting.push(true);
        }
        frames.push(frame((2, 1), Held::Nothing, &[]));
        let c = count(&frames, &potting, 0, &counters);
        assert_eq!(
            c,
            StrategyCount {
                stagings: 2,
                counter_pickups: 2,
                staged_pottings: 2
            }
        );
        assert!(c.uses_strategy());
        // the same moves facing a cell that is not a counter count nothing
        let none = count(&frames, &potting, 0, &BTreeSet::new());
        assert_eq!(none, StrategyCount::default());
    }

    #[test]
    fn a_dispenser_onion_potted_is_not_staged() {
        let counters: BTreeSet<Cell> = [(2, 0)].into_iter().collect();
        let frames = vec![
            frame((2, 1), Held::Nothing, &[]),
            frame((2, 1), Held::Onion, &[]),
            frame((2, 1), Held::Nothing, &[]),
        ];
        let c = count(&frames, &[false, true], 0, &counters);
        assert_eq!(c, StrategyCount::default());
    }
}
