//! The reference's `lossless_state_encoding` (overcooked_ai 1.1.0): 26 stacked grid masks per player.
//!
//! Each player's array has shape (width, height, 26) and is indexed `[x][y][channel]`, like the
//! reference's numpy array (its masks are built as `np.zeros(mdp.shape)` with `mdp.shape == (width,
//! height)`, then stacked on the last axis). It is player-centric: the encoded ("primary") player's
//! channels come before the other player's. The channels, in order:
//!
//! | channels | name | value at a cell |
//! |---|---|---|
//! | 0, 1 | `player_{primary,other}_loc` | 1 where that player stands |
//! | 2..=5 | `player_primary_orientation_{N,S,E,W}` | 1 where the primary player stands, facing that way |
//! | 6..=9 | `player_other_orientation_{N,S,E,W}` | the same for the other player |
//! | 10..=15 | `pot_loc`, `counter_loc`, `onion_disp_loc`, `tomato_disp_loc`, `dish_disp_loc`, `serve_loc` | 1 on that terrain |
//! | 16, 17 | `onions_in_pot`, `tomatoes_in_pot` | ingredient counts of an idle soup in a pot |
//! | 18, 19 | `onions_in_soup`, `tomatoes_in_soup` | ingredient counts of a cooking or ready soup in a pot, or of any soup elsewhere |
//! | 20 | `soup_cook_time_remaining` | cook time minus cooking tick of a cooking or ready soup in a pot |
//! | 21 | `soup_done` | 1 for a ready soup in a pot, and for every soup outside a pot |
//! | 22..=24 | `dishes`, `onions`, `tomatoes` | 1 where one lies or is held |
//! | 25 | `urgency` | 1 everywhere when `horizon - timestep < 40` |
//!
//! Held objects count at their holder's cell (the reference's `all_objects_list` includes them).

use kitchen::{Ingredient, Item, Kitchen, Pos, State, Tile};

use crate::element::Element;
use crate::error::EncodeError;
use crate::Encoded;

/// Number of channels per cell.
pub const CHANNELS: usize = 26;

/// The channel indices, named as the reference names its layers.
pub mod channel {
    /// `player_{primary}_loc`.
    pub const PRIMARY_LOC: usize = 0;
    /// `player_{other}_loc`.
    pub const OTHER_LOC: usize = 1;
    /// `player_{primary}_orientation_0` (N); E, S, W follow in direction-index order.
    pub const PRIMARY_ORIENTATION: usize = 2;
    /// `player_{other}_orientation_0` (N).
    pub const OTHER_ORIENTATION: usize = 6;
    /// `pot_loc`.
    pub const POT_LOC: usize = 10;
    /// `counter_loc`.
    pub const COUNTER_LOC: usize = 11;
    /// `onion_disp_loc`.
    pub const ONION_DISP_LOC: usize = 12;
    /// `tomato_disp_loc`.
    pub const TOMATO_DISP_LOC: usize = 13;
    /// `dish_disp_loc`.
    pub const DISH_DISP_LOC: usize = 14;
    /// `serve_loc`.
    pub const SERVE_LOC: usize = 15;
    /// `onions_in_pot`.
    pub const ONIONS_IN_POT: usize = 16;
    /// `tomatoes_in_pot`.
    pub const TOMATOES_IN_POT: usize = 17;
    /// `onions_in_soup`.
    pub const ONIONS_IN_SOUP: usize = 18;
    /// `tomatoes_in_soup`.
    pub const TOMATOES_IN_SOUP: usize = 19;
    /// `soup_cook_time_remaining`.
    pub const SOUP_COOK_TIME_REMAINING: usize = 20;
    /// `soup_done`.
    pub const SOUP_DONE: usize = 21;
    /// `dishes`.
    pub const DISHES: usize = 22;
    /// `onions`.
    pub const ONIONS: usize = 23;
    /// `tomatoes`.
    pub const TOMATOES: usize = 24;
    /// `urgency`.
    pub const URGENCY: usize = 25;
}

/// Fewer steps left than this turns the urgency channel on (`horizon - timestep < 40`).
const URGENCY_STEPS: i64 = 40;

/// The lossless grid encoder for one kitchen and horizon; reusable, allocation-free per call.
#[derive(Clone, Debug)]
pub struct Lossless {
    // Boxed so the encoder stays a few words wide.
    kitchen: Box<Kitchen>,
    horizon: u32,
    width: usize,
    height: usize,
    /// The terrain channels (10..=15) of every non-floor cell, set once per encoding.
    terrain: Vec<(usize, usize)>,
}

impl Lossless {
    /// An encoder for `kitchen` with the reference's `horizon` (its default is 400); the layout must
    /// have exactly two players.
    pub fn new(kitchen: &Kitchen, horizon: u32) -> Result<Lossless, EncodeError> {
        crate::require_two_players(kitchen)?;
        let (width, height) = (kitchen.width(), kitchen.height());
        let mut terrain = Vec::new();
        for (tile, ch) in [
            (Tile::Pot, channel::POT_LOC),
            (Tile::Counter, channel::COUNTER_LOC),
            (Tile::OnionDispenser, channel::ONION_DISP_LOC),
            (Tile::TomatoDispenser, channel::TOMATO_DISP_LOC),
            (Tile::DishDispenser, channel::DISH_DISP_LOC),
            (Tile::Serving, channel::SERVE_LOC),
        ] {
            for &p in kitchen.positions(tile) {
                terrain.push((cell(p, height) * CHANNELS, ch));
            }
        }
        Ok(Lossless {
            kitchen: Box::new(kitchen.clone()),
            horizon,
            width,
            height,
            terrain,
        })
    }

    /// The horizon the urgency channel counts down to.
    pub fn horizon(&self) -> u32 {
        self.horizon
    }

    /// One player's array shape: `[width, height, 26]`.
    pub fn shape(&self) -> [usize; 3] {
        [self.width, self.height, CHANNELS]
    }

    /// Values in one player's array (`width * height * 26`).
    pub fn len(&self) -> usize {
        self.width * self.height * CHANNELS
    }

    /// Always false (every layout has at least one cell); here for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes player `player`'s array, its length and the state checked (`encode_player`).
    fn write<E: Element>(&self, state: &State, player: usize, out: &mut [E]) -> Encoded {
        out.fill(E::default());
        let one = E::from_i32(1);
        let h = self.height;

        // Rule: terrain masks, fixed by the layout.
        for &(base, ch) in &self.terrain {
            out[base + ch] = one;
        }
        // Rule: urgency, on everywhere in the last 40 steps before the horizon.
        if (self.horizon as i64) - (state.timestep as i64) < URGENCY_STEPS {
            for c in 0..self.width * self.height {
                out[c * CHANNELS + channel::URGENCY] = one;
            }
        }
        // Rule: players, the encoded one first; each marks its cell and its facing.
        for (k, p) in state.players.iter().enumerate() {
            let (loc, orient) = if k == player {
                (channel::PRIMARY_LOC, channel::PRIMARY_ORIENTATION)
            } else {
                (channel::OTHER_LOC, channel::OTHER_ORIENTATION)
            };
            let base = cell(p.pos, h) * CHANNELS;
            out[base + loc] = one;
            out[base + orient + p.facing.index()] = one;
        }
        // Rule: objects, loose ones at their cell and held ones at their holder's.
        let loose = state.objects.iter().map(|o| (o.pos, &o.item));
        let held = state
            .players
            .iter()
            .filter_map(|p| p.held.as_ref().map(|i| (p.pos, i)));
        for (pos, item) in loose.chain(held) {
            let base = cell(pos, h) * CHANNELS;
            let mut add = |ch: usize, v: i32| {
                let slot = &mut out[base + ch];
                *slot = E::from_i32(slot.to_i32() + v);
            };
            match item {
                Item::Dish => add(channel::DISHES, 1),
                Item::Onion => add(channel::ONIONS, 1),
                Item::Tomato => add(channel::TOMATOES, 1),
                Item::Soup(soup) => {
                    let (onions, tomatoes) = counts(soup.ingredients());
                    let in_pot = self.kitchen.tile(pos) == Tile::Pot;
                    if in_pot && soup.is_idle() {
                        // Rule: an idle soup in a pot shows what could still be added to.
                        add(channel::ONIONS_IN_POT, onions);
                        add(channel::TOMATOES_IN_POT, tomatoes);
                    } else if in_pot {
                        // Rule: a cooking or ready soup in a pot shows its contents and time left.
                        add(channel::ONIONS_IN_SOUP, onions);
                        add(channel::TOMATOES_IN_SOUP, tomatoes);
                        let left = self.kitchen.cook_time(soup) as i32 - soup.cooking_tick;
                        add(channel::SOUP_COOK_TIME_REMAINING, left);
                        if self.kitchen.is_ready(soup) {
                            add(channel::SOUP_DONE, 1);
                        }
                    } else {
                        // Rule: a soup outside a pot (on a counter or a dish) counts as done.
                        add(channel::ONIONS_IN_SOUP, onions);
                        add(channel::TOMATOES_IN_SOUP, tomatoes);
                        add(channel::SOUP_DONE, 1);
                    }
                }
            }
        }
        Ok(())
    }
}

encoder_api!(Lossless, crate::Kind::Lossless, "[x][y][channel]");

/// The flat index of cell `p` in a `[x][y]` array of `height` rows.
#[inline]
fn cell(p: Pos, height: usize) -> usize {
    p.x as usize * height + p.y as usize
}

/// Onion and tomato counts of a soup's ingredients.
pub(crate) fn counts(ingredients: &[Ingredient]) -> (i32, i32) {
    let onions = ingredients
        .iter()
        .filter(|i| **i == Ingredient::Onion)
        .count() as i32;
    (onions, ingredients.len() as i32 - onions)
}
