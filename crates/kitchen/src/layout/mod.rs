//! A parsed `.layout` file: terrain, start cells, orders, rewards and the resolved recipe book.
//!
//! Parsing is pure (text in, `Layout` or a located error out; see `Layout::parse` in `layout/parse.rs`);
//! finding files on disk is the `layouts` crate's job. The text is a Python literal (kitchen-rules.md 2.1),
//! read by [`crate::pyliteral`].

use std::fmt;

use crate::geom::Pos;
use crate::pyliteral::Loc;
use crate::recipe::{Recipe, MAX_INGREDIENTS};
use crate::tile::Tile;

// Parsing lives in this folder's files (owned with this one) so that each reads in one sitting.
mod grid;
mod parse;
mod recipes;

/// Shaped-reward constants (the reference's `rew_shaping_params`).
#[derive(Clone, Debug, PartialEq)]
pub struct Shaping {
    /// `PLACEMENT_IN_POT_REW` (3 by default).
    pub placement_in_pot: f64,
    /// `DISH_PICKUP_REWARD` (3).
    pub dish_pickup: f64,
    /// `SOUP_PICKUP_REWARD` (5).
    pub soup_pickup: f64,
    /// `DISH_DISP_DISTANCE_REW` (unused by the reference, kept for round trips).
    pub dish_disp_distance: f64,
    /// `POT_DISTANCE_REW` (unused).
    pub pot_distance: f64,
    /// `SOUP_DISTANCE_REW` (unused).
    pub soup_distance: f64,
}

impl Default for Shaping {
    fn default() -> Shaping {
        Shaping {
            placement_in_pot: 3.0,
            dish_pickup: 3.0,
            soup_pickup: 5.0,
            dish_disp_distance: 0.0,
            pot_distance: 0.0,
            soup_distance: 0.0,
        }
    }
}

/// Value and cook time of every recipe, resolved with the reference's precedence rules, per layout.
#[derive(Clone, Debug, PartialEq)]
pub struct RecipeBook {
    /// Most ingredients a pot takes (`max_num_ingredients`, default 3).
    pub max_ingredients: usize,
    /// `values[onions][tomatoes]`.
    pub values: [[f64; MAX_INGREDIENTS + 1]; MAX_INGREDIENTS + 1],
    /// `times[onions][tomatoes]`, in ticks.
    pub times: [[u32; MAX_INGREDIENTS + 1]; MAX_INGREDIENTS + 1],
}

impl RecipeBook {
    /// The delivery value of a recipe before order rules.
    pub fn value(&self, r: Recipe) -> f64 {
        self.values[r.onions as usize][r.tomatoes as usize]
    }

    /// The cook time of a recipe in ticks.
    pub fn time(&self, r: Recipe) -> u32 {
        self.times[r.onions as usize][r.tomatoes as usize]
    }

    /// Every legal recipe (1..=max ingredients), in recipe order.
    pub fn all_recipes(&self) -> Vec<Recipe> {
        let mut v = Vec::new();
        for o in 0..=self.max_ingredients {
            for t in 0..=(self.max_ingredients - o) {
                if o + t > 0 {
                    v.push(Recipe::new(o as u8, t as u8));
                }
            }
        }
        v.sort();
        v
    }
}

/// A validated layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Name (file stem or given name).
    pub name: String,
    /// The file's full text, kept so logs can embed it.
    pub source: String,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Terrain, row-major: index `y * width + x`.
    pub tiles: Vec<Tile>,
    /// Start cell of player k at index k.
    pub start_positions: Vec<Pos>,
    /// `start_all_orders`, sorted; empty means every recipe.
    pub all_orders: Vec<Recipe>,
    /// `start_bonus_orders`, sorted.
    pub bonus_orders: Vec<Recipe>,
    /// Multiplier for bonus orders (2 by default; may be infinite).
    pub order_bonus: f64,
    /// Shaped-reward constants.
    pub shaping: Shaping,
    /// Resolved recipe values and times.
    pub recipes: RecipeBook,
    /// Whether cooking starts by itself at three ingredients.
    pub old_dynamics: bool,
    /// The layout's own `start_state` in `to_dict` form, if it has one.
    pub start_state: Option<serde_json::Value>,
    /// Where the layout came from (a file path or `builtin:NAME`); prefixes every error.
    pub origin: String,
    /// Things the reference silently accepts but are probably mistakes (unknown or repeated keys).
    pub warnings: Vec<String>,
}

/// A bad layout: where (origin and, when known, line:col) and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct LayoutError {
    /// The file path or `builtin:NAME`.
    pub origin: String,
    /// The 1-based line and column in the file, when the problem has one place.
    pub loc: Option<Loc>,
    /// What was expected and what was found.
    pub message: String,
}

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.loc {
            Some(loc) => write!(f, "{}:{}: {}", self.origin, loc, self.message),
            None => write!(f, "{}: {}", self.origin, self.message),
        }
    }
}

impl Layout {
    /// The row-major index of `p` into [`Layout::tiles`], if `p` is inside the grid.
    #[inline]
    pub fn index(&self, p: Pos) -> Option<usize> {
        let (x, y) = (p.x as usize, p.y as usize);
        (x < self.width && y < self.height).then(|| y * self.width + x)
    }

    /// The tile at `p` (out-of-range cells read as counters).
    #[inline]
    pub fn tile(&self, p: Pos) -> Tile {
        self.index(p).map_or(Tile::Counter, |i| self.tiles[i])
    }

    /// The grid as text: rows joined by `\n`, start cells shown as their player digit.
    pub fn grid_string(&self) -> String {
        let mut rows: Vec<Vec<char>> = self
            .tiles
            .chunks(self.width.max(1))
            .map(|row| row.iter().map(|t| t.to_char()).collect())
            .collect();
        for (k, p) in self.start_positions.iter().enumerate() {
            let digit = char::from_digit(k as u32 + 1, 10).unwrap_or('?');
            if let Some(cell) = rows
                .get_mut(p.y as usize)
                .and_then(|r| r.get_mut(p.x as usize))
            {
                *cell = digit;
            }
        }
        rows.into_iter()
            .map(|r| r.into_iter().collect::<String>())
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The same layout with old dynamics switched on or off; old dynamics need every order to have
    /// exactly three ingredients (the reference asserts this).
    pub fn with_old_dynamics(mut self, old_dynamics: bool) -> Result<Layout, LayoutError> {
        if old_dynamics {
            if let Some(bad) = self.all_orders.iter().find(|r| r.len() != 3) {
                return Err(LayoutError {
                    origin: self.origin.clone(),
                    loc: None,
                    message: parse::old_dynamics_message(*bad),
                });
            }
        }
        self.old_dynamics = old_dynamics;
        Ok(self)
    }
}
