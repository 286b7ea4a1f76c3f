//! The dynamic part of a game: players, loose objects, orders and the clock.
//!
//! Plain data with public fields so bots and tests can build and read states directly. Everything that
//! needs the layout's recipe book (cook times, JSON soup fields) lives on [`crate::Kitchen`].

use crate::geom::{Direction, Pos};
use crate::recipe::{Ingredient, Recipe, MAX_INGREDIENTS};

/// A soup: ingredients in the order they went in, and the cooking clock.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Soup {
    /// Ingredients in insertion order; only the first `len` are meaningful.
    pub ingredients: [Ingredient; MAX_INGREDIENTS],
    /// How many ingredients are in.
    pub len: u8,
    /// `-1` while idle, else ticks cooked so far (capped at the cook time).
    pub cooking_tick: i32,
}

impl Soup {
    /// An idle soup with no ingredients.
    pub const fn empty() -> Soup {
        Soup {
            ingredients: [Ingredient::Onion; MAX_INGREDIENTS],
            len: 0,
            cooking_tick: -1,
        }
    }

    /// A soup with these ingredients (at most [`MAX_INGREDIENTS`]; extra ones are dropped) and
    /// cooking tick (`-1` idle).
    pub fn new(ingredients: &[Ingredient], cooking_tick: i32) -> Soup {
        let mut soup = Soup::empty();
        for (slot, ing) in soup.ingredients.iter_mut().zip(ingredients) {
            *slot = *ing;
            soup.len += 1;
        }
        soup.cooking_tick = cooking_tick;
        soup
    }

    /// The ingredients, in insertion order.
    #[inline]
    pub fn ingredients(&self) -> &[Ingredient] {
        &self.ingredients[..self.len as usize]
    }

    /// The recipe these ingredients make.
    #[inline]
    pub fn recipe(&self) -> Recipe {
        // Cooking reads this for every cooking soup every step. Tomatoes are 1 and onions 0, so the
        // tomato count is the sum of the first `len` bytes: masked and summed by one multiply, where
        // counting through the slice was a loop and a branch per ingredient.
        let len = self.ingredients().len();
        let [a, b, c, d, e] = self.ingredients.map(|i| i as u8);
        let bytes = u64::from_le_bytes([a, b, c, d, e, 0, 0, 0]);
        let mask = (1u64 << (8 * len)) - 1;
        let tomatoes = ((bytes & mask).wrapping_mul(0x0101_0101_0101_0101) >> 56) as u8;
        Recipe::new(self.len - tomatoes, tomatoes)
    }

    /// Whether cooking has not begun.
    pub const fn is_idle(&self) -> bool {
        self.cooking_tick < 0
    }
}

/// What can sit on a counter, in a pot, or in a player's hands.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Item {
    /// `"onion"`
    Onion,
    /// `"tomato"`
    Tomato,
    /// `"dish"`
    Dish,
    /// `"soup"`, in a pot, on a counter or on a dish in hand.
    Soup(Soup),
}

impl Item {
    /// The reference's object name.
    pub const fn name(&self) -> &'static str {
        match self {
            Item::Onion => "onion",
            Item::Tomato => "tomato",
            Item::Dish => "dish",
            Item::Soup(_) => "soup",
        }
    }
}

/// An object that nobody holds, at its cell.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Object {
    /// Its cell (a counter or a pot).
    pub pos: Pos,
    /// What it is.
    pub item: Item,
}

/// One chef.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Player {
    /// Current cell (always floor).
    pub pos: Pos,
    /// Facing direction.
    pub facing: Direction,
    /// What the player holds; its position is the player's.
    pub held: Option<Item>,
}

/// A whole game state, as the reference's `OvercookedState`.
///
/// `clone_from` reuses the target's buffers, so copying a state into one of the same kitchen does not
/// allocate (the derived one would build a fresh clone).
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct State {
    /// Players in index order.
    pub players: Vec<Player>,
    /// Non-held objects in the reference's dict insertion order.
    pub objects: Vec<Object>,
    /// Bonus orders, sorted in recipe order.
    pub bonus_orders: Vec<Recipe>,
    /// Allowed orders, sorted in recipe order; empty means every recipe.
    pub all_orders: Vec<Recipe>,
    /// Steps taken since the start.
    pub timestep: u32,
}

impl Clone for State {
    fn clone(&self) -> State {
        State {
            players: self.players.clone(),
            objects: self.objects.clone(),
            bonus_orders: self.bonus_orders.clone(),
            all_orders: self.all_orders.clone(),
            timestep: self.timestep,
        }
    }

    fn clone_from(&mut self, src: &State) {
        self.players.clone_from(&src.players);
        self.objects.clone_from(&src.objects);
        self.bonus_orders.clone_from(&src.bonus_orders);
        self.all_orders.clone_from(&src.all_orders);
        self.timestep = src.timestep;
    }
}

impl State {
    /// The non-held object at `pos`, if any.
    #[inline]
    pub fn object_at(&self, pos: Pos) -> Option<&Object> {
        self.objects.iter().find(|o| o.pos == pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `recipe` counts by a masked multiply; this checks it against counting one by one for every
    /// ingredient sequence up to the maximum, with tomatoes left in the unused slots (which it must
    /// ignore).
    #[test]
    fn recipe_counts_every_ingredient_sequence_and_ignores_unused_slots() {
        for len in 0..=MAX_INGREDIENTS {
            for bits in 0u32..(1 << len) {
                let mut soup = Soup::empty();
                soup.ingredients = [Ingredient::Tomato; MAX_INGREDIENTS];
                for k in 0..len {
                    if bits & (1 << k) == 0 {
                        soup.ingredients[k] = Ingredient::Onion;
                    }
                }
                soup.len = len as u8;
                let onions = soup
                    .ingredients()
                    .iter()
                    .filter(|i| **i == Ingredient::Onion)
                    .count() as u8;
                assert_eq!(
                    soup.recipe(),
                    Recipe::new(onions, len as u8 - onions),
                    "{:?}",
                    soup.ingredients()
                );
            }
        }
    }
}
