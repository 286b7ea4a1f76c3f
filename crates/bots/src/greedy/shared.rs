//! What every greedy agent of one terrain shares: the planner, the kitchen's features, the
//! fallback's goals, each cell's floor neighbours, the choices greedy has already made, and the
//! back-off's [`backoff::Terrain`] with the fields it has searched.
//!
//! All of it depends on the terrain alone, so thousands of games of one layout (a `VectorKitchen`
//! with a greedy partner per game, a server's rooms) need one copy that stays in cache, not one
//! per agent. The kept choices are the part that changes: without `hl_temp`, greedy's goal and
//! first action depend on the state only through its situation and its start node, so a choice one
//! agent made holds for every agent of the terrain. [`Choices`] keeps them in atomic words, each
//! holding its whole key and its choice: an agent on another thread reads a whole entry or none,
//! so a lost or overwritten entry costs a search, never a different answer.

use super::{fallback_goals, Features, Situation};
use crate::backoff;
use crate::planner::{MotionPlanner, NodeId};
use kitchen::{Action, Direction, Kitchen, Tile};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The tables every greedy agent of one terrain shares (see the module docs); build one per
/// terrain with [`GreedyShared::new`] and hand it to [`super::Greedy::with_shared`].
#[derive(Debug)]
pub struct GreedyShared {
    pub(super) planner: Arc<MotionPlanner>,
    pub(super) features: Features,
    /// The fallback's goals: every valid goal of the onion and tomato dispensers, pots and dish
    /// dispensers (that order, as the reference lists them) with the feature it faces.
    pub(super) fallback: Vec<(NodeId, kitchen::Pos)>,
    /// Per floor cell (the planner's cell order): bit k set if the cell's neighbour in direction
    /// `Direction::ALL[k]` is floor (what `auto_unstuck` reads of the terrain).
    pub(super) floor_around: Vec<u8>,
    pub(super) choices: Choices,
    /// What the back-off's searches know of the terrain, and the fields they searched (shared
    /// with the task bots of the terrain when built through [`crate::Resources::greedy`]).
    pub(crate) backoff: Arc<backoff::Terrain>,
}

impl GreedyShared {
    /// The tables for `kitchen`'s terrain, planning with `planner`, which must be built as
    /// [`super::Greedy::new`] builds it: `MotionPlanner::new(kitchen.layout(), &[])`, and backing
    /// off on `backoff` (a terrain other than `kitchen`'s is replaced at the first search).
    ///
    /// Panics if `planner`'s terrain is not `kitchen`'s.
    pub fn new(
        kitchen: &Kitchen,
        planner: Arc<MotionPlanner>,
        backoff: Arc<backoff::Terrain>,
    ) -> GreedyShared {
        GreedyShared::with_slots(kitchen, planner, backoff, SLOTS_PER_START)
    }

    /// [`GreedyShared::new`] keeping `per_start` choices per start node (tests make it small, so
    /// situations share slots).
    pub(super) fn with_slots(
        kitchen: &Kitchen,
        planner: Arc<MotionPlanner>,
        backoff: Arc<backoff::Terrain>,
        per_start: usize,
    ) -> GreedyShared {
        assert!(
            planner.plans_for(kitchen.layout(), &[]),
            "greedy: the planner was built for another layout"
        );
        let features = Features::of(kitchen);
        let fallback = fallback_goals(&planner, &features);
        let floor_around = planner
            .cells()
            .iter()
            .map(|p| {
                Direction::ALL
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| kitchen.tile(p.step(**d)) == Tile::Floor)
                    .fold(0u8, |m, (k, _)| m | 1 << k)
            })
            .collect();
        let choices = Choices::new(planner.num_nodes(), per_start);
        GreedyShared {
            backoff,
            planner,
            features,
            fallback,
            floor_around,
            choices,
        }
    }

    /// Whether these tables are for `kitchen`'s terrain.
    pub fn plans_for(&self, kitchen: &Kitchen) -> bool {
        self.planner.plans_for(kitchen.layout(), &[])
    }

    /// The planner the agents plan with.
    pub fn planner(&self) -> &Arc<MotionPlanner> {
        &self.planner
    }
}

/// How many situations a start node keeps choices for (a power of two): a start node sees a few
/// dozen situations in play (what we hold, whether the other chef holds a dish, each pot's status).
pub(super) const SLOTS_PER_START: usize = 64;

/// Kept choices by (start node, situation): a row of slots per start node, each situation in the
/// slot its hash names (a situation taking the slot drops the one there).
///
/// An entry is one word: bits 0-39 the situation without its floor component (bits 16-55 of a
/// [`Situation`]; the start node implies the component), bits 40-42 the first action
/// ([`Action::index`], or [`NO_GOAL`]), bits 43-58 the goal node. [`EMPTY`] is never an entry: a
/// situation's bits 19-23 are 0, so an entry's bits 3-7 are.
#[derive(Debug)]
pub(super) struct Choices {
    slots: Box<[AtomicU64]>,
    /// log2 of the slots per start node.
    row_bits: u32,
}

/// An empty slot.
const EMPTY: u64 = u64::MAX;
/// The action code of "no goal: STAY".
const NO_GOAL: u64 = 7;

impl Choices {
    /// A table for a planner of `nodes` nodes with `per_start` slots (a power of two) per node.
    pub(super) fn new(nodes: usize, per_start: usize) -> Choices {
        assert!(
            per_start.is_power_of_two(),
            "slots per start: a power of two"
        );
        Choices {
            slots: (0..nodes * per_start)
                .map(|_| AtomicU64::new(EMPTY))
                .collect(),
            row_bits: per_start.trailing_zeros(),
        }
    }

    /// The slot of (`situation`, `start`), if the table has one.
    #[inline]
    fn slot(&self, key: u64, start: NodeId) -> Option<&AtomicU64> {
        let within = if self.row_bits == 0 {
            0
        } else {
            (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - self.row_bits)) as usize
        };
        self.slots.get(((start as usize) << self.row_bits) + within)
    }

    /// The choice kept for `situation` from `start`: `Some(None)` for no goal (STAY), `None` if
    /// none is kept.
    #[inline]
    pub(super) fn get(
        &self,
        situation: Situation,
        start: NodeId,
    ) -> Option<Option<(NodeId, Action)>> {
        let key = situation >> 16;
        let e = self.slot(key, start)?.load(Ordering::Relaxed);
        // An empty slot's key bits are never a situation's.
        if e & KEY_MASK != key {
            return None;
        }
        let code = (e >> 40 & 7) as usize;
        if code as u64 == NO_GOAL {
            return Some(None);
        }
        Some(Some(((e >> 43) as NodeId, Action::ALL[code])))
    }

    /// Keeps `choice` (`None`: no goal) for `situation` from `start`.
    #[inline]
    pub(super) fn put(
        &self,
        situation: Situation,
        start: NodeId,
        choice: Option<(NodeId, Action)>,
    ) {
        let key = situation >> 16;
        debug_assert!(
            key & !KEY_MASK == 0 && key & 0xF8 == 0,
            "situation {situation:#x}"
        );
        let value = match choice {
            None => NO_GOAL << 40,
            Some((goal, a)) => (a.index() as u64) << 40 | u64::from(goal) << 43,
        };
        if let Some(s) = self.slot(key, start) {
            s.store(key | value, Ordering::Relaxed);
        }
    }
}

/// The situation bits of an entry.
const KEY_MASK: u64 = (1 << 40) - 1;

#[cfg(test)]
mod tests {
    use super::*;

    /// Every choice reads back as kept, in every slot count; a situation or start that only
    /// shares the slot reads nothing.
    #[test]
    fn choices_read_back_what_was_kept_and_nothing_else() {
        for per_start in [1, 4, 64] {
            let t = Choices::new(40, per_start);
            let situations = [
                0u64,
                1 << 16 | 2 << 24,
                3 << 16 | 1 << 18 | 255 << 24 | 254 << 32 | 4 << 40 | 255 << 48,
            ];
            for (i, &s) in situations.iter().enumerate() {
                for start in [0 as NodeId, 7, 39] {
                    let choice = match i {
                        0 => None,
                        _ => Some((
                            start * 3 + i as NodeId,
                            Action::ALL[(i + start as usize) % 6],
                        )),
                    };
                    // The component (bits 0-15) is implied by the start node.
                    t.put(s | 5, start, choice);
                    assert_eq!(t.get(s | 5, start), Some(choice), "{s:#x} from {start}");
                    assert_eq!(t.get((s ^ 1 << 17) | 5, start), None);
                    assert_eq!(t.get((s ^ 1 << 24) | 5, start), None);
                    assert_eq!(t.get(s | 5, start + 1), None);
                }
            }
            // A start the table has no row for keeps nothing.
            t.put(0, 40, Some((1, Action::North)));
            assert_eq!(t.get(0, 40), None);
        }
        // The highest node reads back.
        let t = Choices::new(4, 1);
        t.put(0, 1, Some((NodeId::MAX, Action::Interact)));
        assert_eq!(t.get(0, 1), Some(Some((NodeId::MAX, Action::Interact))));
    }
}
