//! The reference's `featurize_state` (overcooked_ai 1.1.0): a flat, hand-designed feature vector per
//! player.
//!
//! Each player's vector has `2 * (num_pots * 10 + 26) + 4` values (96 for two pots), the reference's
//! `num_players * (num_pots * 10 + 28)`. It is player-centric:
//! `[own block, other player's block, other.pos - own.pos (2), own.pos (2)]`, where a player's block is
//! (in the reference's dict insertion order, which its docstring gets wrong: issue #165):
//!
//! | offset | len | feature |
//! |---|---|---|
//! | 0 | 4 | `orientation`: one-hot N, S, E, W |
//! | 4 | 4 | `objs`: one-hot held object onion, soup, dish, tomato (all 0 when empty-handed) |
//! | 8 | 2 | `closest_onion`: (dx, dy) to the closest onion dispenser or counter onion |
//! | 10 | 2 | `closest_tomato` |
//! | 12 | 2 | `closest_dish` |
//! | 14 | 2 | `closest_soup`: counter soups only |
//! | 16 | 2 | `closest_soup_n_onions`, `closest_soup_n_tomatoes` |
//! | 18 | 2 | `closest_serving` |
//! | 20 | 2 | `closest_empty_counter` |
//! | 22 | 10 per pot | `closest_pot_j`: exists, is_empty, is_full, is_cooking, is_ready, num_onions, num_tomatoes, cook_time, (dx, dy) |
//! | 22 + 10 n | 4 | `wall_{N,S,E,W}`: 1 unless the neighbouring cell is floor |
//!
//! "Closest" is the reference's `min_cost_to_feature` on a motion planner built with
//! `NO_COUNTERS_PARAMS` (no counter is a valid goal, so counter items and empty counters are never
//! found: those deltas are always (0, 0)); ties go to the first in list order; (dx, dy) is the
//! feature's position minus the player's, and (0, 0) when nothing is found or the player holds one.

use kitchen::{Direction, Item, Kitchen, Pos, State, Tile};
use planner::{MotionPlanner, NodeId};

use crate::element::Element;
use crate::error::EncodeError;
use crate::lossless::counts;
use crate::Encoded;

encoder_api!(Featurizer, crate::Kind::Featurized, "[feature]");

/// Values per pot in a player's block.
pub const POT_FEATURES: usize = 10;
/// Values in a player's block besides the pots.
pub const BLOCK_BASE: usize = 26;

/// The object one-hot order, the reference's `IDX_TO_OBJ`.
const OBJ_ONION: usize = 0;
const OBJ_SOUP: usize = 1;
const OBJ_DISH: usize = 2;
const OBJ_TOMATO: usize = 3;

/// What a "closest X" feature looks for (the reference's `name` argument).
#[derive(Copy, Clone, PartialEq, Eq)]
enum Target {
    Onion,
    Tomato,
    Dish,
    Soup,
    Serving,
    EmptyCounter,
}

impl Target {
    /// The terrain listed first (`get_{onion,tomato,dish}_dispenser_locations`,
    /// `get_serving_locations`).
    fn terrain(self) -> Option<Tile> {
        match self {
            Target::Onion => Some(Tile::OnionDispenser),
            Target::Tomato => Some(Tile::TomatoDispenser),
            Target::Dish => Some(Tile::DishDispenser),
            Target::Serving => Some(Tile::Serving),
            Target::Soup | Target::EmptyCounter => None,
        }
    }

    /// Whether an object is this target by name: a held one makes the feature (0, 0), a counter one
    /// is a candidate after the terrain (`counter_objects[name]`).
    fn is(self, item: &Item) -> bool {
        matches!(
            (self, item),
            (Target::Onion, Item::Onion)
                | (Target::Tomato, Item::Tomato)
                | (Target::Dish, Item::Dish)
                | (Target::Soup, Item::Soup(_))
        )
    }
}

/// The featurized encoder for one kitchen and pot count; reusable, allocation-free per call.
#[derive(Clone, Debug)]
pub struct Featurizer {
    // Boxed so the encoder stays a few words wide (callers keep it in enums beside `Lossless`).
    kitchen: Box<Kitchen>,
    planner: Box<MotionPlanner>,
    num_pots: usize,
    width: usize,
    height: usize,
}

impl Featurizer {
    /// An encoder for `kitchen` describing the `num_pots` closest pots (the reference's default is
    /// 2); the layout must have exactly two players.
    pub fn new(kitchen: &Kitchen, num_pots: usize) -> Result<Featurizer, EncodeError> {
        crate::require_two_players(kitchen)?;
        Ok(Featurizer {
            // NO_COUNTERS_PARAMS: `counter_goals` is empty.
            planner: Box::new(MotionPlanner::new(kitchen.layout(), &[])),
            kitchen: Box::new(kitchen.clone()),
            num_pots,
            width: kitchen.width(),
            height: kitchen.height(),
        })
    }

    /// How many pots each player's block describes.
    pub fn num_pots(&self) -> usize {
        self.num_pots
    }

    /// Values in one player's block (`num_pots * 10 + 26`).
    pub fn block_len(&self) -> usize {
        self.num_pots * POT_FEATURES + BLOCK_BASE
    }

    /// Values in one player's vector (`2 * block_len() + 4`; 96 for two pots).
    pub fn len(&self) -> usize {
        2 * self.block_len() + 4
    }

    /// Always false; here for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// One player's array shape: `[len()]`.
    pub fn shape(&self) -> [usize; 1] {
        [self.len()]
    }

    /// Writes player `player`'s vector, its length and the state checked (`encode_player`).
    fn write<E: Element>(&self, state: &State, player: usize, out: &mut [E]) -> Encoded {
        let other = 1 - player;
        let n = self.block_len();
        let (own, rest) = out.split_at_mut(n);
        let (theirs, tail) = rest.split_at_mut(n);
        self.block(state, player, own)?;
        self.block(state, other, theirs)?;
        let (me, them) = (state.players[player].pos, state.players[other].pos);
        let mut w = Writer::new(tail);
        // Rule: the other player's position relative to this one (`pos_distance(p_j, p_i)`).
        w.delta(Some(them), me);
        // Rule: this player's absolute position.
        w.put(me.x as i32);
        w.put(me.y as i32);
        Ok(())
    }

    /// Player `k`'s block (the reference's `p{k}_*` features in insertion order).
    fn block<E: Element>(&self, state: &State, k: usize, out: &mut [E]) -> Result<(), EncodeError> {
        let p = &state.players[k];
        let start = self
            .planner
            .node(p.pos, p.facing)
            .ok_or(EncodeError::PlayerOffFloor {
                player: k,
                x: p.pos.x,
                y: p.pos.y,
            })?;
        let mut w = Writer::new(out);

        // Rule: orientation, one-hot in direction-index order.
        w.one_hot(4, Some(p.facing.index()));
        // Rule: held object, one-hot in `IDX_TO_OBJ` order (onion, soup, dish, tomato).
        w.one_hot(
            4,
            p.held.as_ref().map(|item| match item {
                Item::Onion => OBJ_ONION,
                Item::Soup(_) => OBJ_SOUP,
                Item::Dish => OBJ_DISH,
                Item::Tomato => OBJ_TOMATO,
            }),
        );
        // Rule: the closest of each target, (0, 0) when held or unreachable.
        for target in [
            Target::Onion,
            Target::Tomato,
            Target::Dish,
            Target::Soup,
            Target::Serving,
            Target::EmptyCounter,
        ] {
            let found = if p.held.as_ref().is_some_and(|i| target.is(i)) {
                None
            } else {
                self.closest(start, self.candidates(state, target))
            };
            w.delta(found, p.pos);
            if target == Target::Soup {
                // Rule: the closest soup's ingredients: the held soup's, else the soup found, else 0.
                let soup = match (&p.held, found) {
                    (Some(Item::Soup(s)), _) => Some(*s),
                    (_, Some(at)) => match state.object_at(at).map(|o| o.item) {
                        Some(Item::Soup(s)) => Some(s),
                        _ => None,
                    },
                    _ => None,
                };
                let (onions, tomatoes) = soup.map_or((0, 0), |s| counts(s.ingredients()));
                w.put(onions);
                w.put(tomatoes);
            }
        }
        // Rule: the j-th closest reachable pot (closest first, ties in pot list order); all 0 past
        // the reachable ones.
        let mut last: Option<(u32, usize)> = None;
        for _ in 0..self.num_pots {
            match self.next_pot(start, last) {
                Some((cost, i)) => {
                    self.pot(state, self.kitchen.positions(Tile::Pot)[i], p.pos, &mut w);
                    last = Some((cost, i));
                }
                None => w.zeros(POT_FEATURES),
            }
        }
        // Rule: walls, 1 unless the neighbouring cell (N, S, E, W) is floor.
        for d in Direction::ALL {
            w.put(i32::from(!self.neighbour_is_floor(p.pos, d)));
        }
        debug_assert!(w.done());
        Ok(())
    }

    /// The cells a "closest X" feature searches, in the reference's list order.
    fn candidates<'a>(
        &'a self,
        state: &'a State,
        target: Target,
    ) -> impl Iterator<Item = Pos> + 'a {
        let k = &self.kitchen;
        let fixed = target.terrain().map_or(&[][..], |t| k.positions(t));
        // Counter objects of the kind, in the state's object order (`get_counter_objects_dict`).
        let on_counters = state.objects.iter().filter_map(move |o| {
            (target.is(&o.item) && k.tile(o.pos) == Tile::Counter).then_some(o.pos)
        });
        // Empty counters in row-major order (`get_empty_counter_locations`).
        let empty = k
            .positions(Tile::Counter)
            .iter()
            .copied()
            .filter(move |&c| target == Target::EmptyCounter && state.object_at(c).is_none());
        fixed.iter().copied().chain(on_counters).chain(empty)
    }

    /// `min_cost_to_feature(..., with_argmin=True)`'s argmin over `features` (first on ties).
    fn closest(&self, start: NodeId, features: impl Iterator<Item = Pos>) -> Option<Pos> {
        let mut best: Option<(u32, Pos)> = None;
        for f in features {
            if let Some(c) = self.cost_to(start, f) {
                if best.is_none_or(|(bc, _)| c < bc) {
                    best = Some((c, f));
                }
            }
        }
        best.map(|(_, f)| f)
    }

    /// The smallest plan cost from `start` to any valid goal of `feature`.
    fn cost_to(&self, start: NodeId, feature: Pos) -> Option<u32> {
        self.planner
            .goals_for(feature)
            .filter_map(|g| self.planner.plan_cost(start, g))
            .min()
    }

    /// The reachable pot after `last` in (cost, list index) order: repeatedly taking the closest and
    /// removing it from the list, as the reference does, visits pots in exactly this order.
    fn next_pot(&self, start: NodeId, last: Option<(u32, usize)>) -> Option<(u32, usize)> {
        let mut best: Option<(u32, usize)> = None;
        for (i, &pot) in self.kitchen.positions(Tile::Pot).iter().enumerate() {
            let Some(c) = self.cost_to(start, pot) else {
                continue;
            };
            if last.is_some_and(|l| (c, i) <= l) {
                continue;
            }
            if best.is_none_or(|b| (c, i) < b) {
                best = Some((c, i));
            }
        }
        best
    }

    /// One pot's ten features (`make_pot_feature`).
    fn pot<E: Element>(&self, state: &State, pot: Pos, me: Pos, w: &mut Writer<'_, E>) {
        let k = &self.kitchen;
        let soup = match state.object_at(pot).map(|o| o.item) {
            Some(Item::Soup(s)) => Some(s),
            _ => None,
        };
        let max = k.max_ingredients();
        // (is_empty, is_full, is_cooking, is_ready) as `get_pot_states` classifies the pot.
        let (empty, full, cooking, ready) = match soup {
            None => (1, 0, 0, 0),
            Some(s) if k.is_ready(&s) => (0, 1, 0, 1),
            Some(s) if !s.is_idle() => (0, 1, 1, 0),
            Some(s) => (0, i32::from(s.len as usize == max), 0, 0),
        };
        let (onions, tomatoes) = soup.map_or((0, 0), |s| counts(s.ingredients()));
        // Rule: cook time remaining, 0 while idle (`max(0, cook_time - tick)` otherwise).
        let cook_left = soup.map_or(0, |s| {
            if s.is_idle() {
                0
            } else {
                (k.cook_time(&s) as i32 - s.cooking_tick).max(0)
            }
        });
        w.put(1);
        for v in [empty, full, cooking, ready, onions, tomatoes, cook_left] {
            w.put(v);
        }
        w.delta(Some(pot), me);
    }

    /// Whether the cell next to `p` in direction `d` is floor, reading the terrain as the reference
    /// does (`terrain_mtx[y][x]`: an index of -1 wraps to the last column or row).
    fn neighbour_is_floor(&self, p: Pos, d: Direction) -> bool {
        let (dx, dy) = d.vector();
        let wrap = |v: i32, n: usize| if v < 0 { v + n as i32 } else { v };
        let x = wrap(p.x as i32 + dx as i32, self.width);
        let y = wrap(p.y as i32 + dy as i32, self.height);
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return false;
        }
        self.kitchen.tile(Pos::new(x as u8, y as u8)) == Tile::Floor
    }
}

/// A cursor that writes feature values in order.
struct Writer<'a, E> {
    out: &'a mut [E],
    at: usize,
}

impl<'a, E: Element> Writer<'a, E> {
    fn new(out: &'a mut [E]) -> Writer<'a, E> {
        Writer { out, at: 0 }
    }

    fn put(&mut self, v: i32) {
        self.out[self.at] = E::from_i32(v);
        self.at += 1;
    }

    fn zeros(&mut self, n: usize) {
        for _ in 0..n {
            self.put(0);
        }
    }

    fn one_hot(&mut self, n: usize, hot: Option<usize>) {
        for i in 0..n {
            self.put(i32::from(hot == Some(i)));
        }
    }

    /// `get_deltas_to_location`: `to - from` as (x, y) (the reference names them (dy, dx)), or (0, 0).
    fn delta(&mut self, to: Option<Pos>, from: Pos) {
        match to {
            Some(t) => {
                self.put(t.x as i32 - from.x as i32);
                self.put(t.y as i32 - from.y as i32);
            }
            None => self.zeros(2),
        }
    }

    fn done(&self) -> bool {
        self.at == self.out.len()
    }
}
