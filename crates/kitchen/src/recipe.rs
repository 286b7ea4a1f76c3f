//! Ingredients and recipes (kitchen-rules.md 1.7).
//!
//! A recipe is a multiset of ingredients, so it is stored as two counts; its order is the reference's
//! `int(recipe)` order, which is also the order orders are serialized in.

/// The most ingredients a soup may hold (the reference's `max_num_ingredients` cap this port supports).
pub const MAX_INGREDIENTS: usize = 5;

/// An ingredient; `"onion"` sorts before `"tomato"`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ingredient {
    /// `"onion"` (0: [`crate::Soup::recipe`] sums the ingredients' values to count tomatoes).
    Onion = 0,
    /// `"tomato"` (1).
    Tomato = 1,
}

impl Ingredient {
    /// The reference's object name.
    pub const fn name(self) -> &'static str {
        match self {
            Ingredient::Onion => "onion",
            Ingredient::Tomato => "tomato",
        }
    }
}

/// A recipe: how many onions and tomatoes (at least one in all).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Recipe {
    /// Number of onions.
    pub onions: u8,
    /// Number of tomatoes.
    pub tomatoes: u8,
}

impl Recipe {
    /// Builds a recipe from counts.
    pub const fn new(onions: u8, tomatoes: u8) -> Recipe {
        Recipe { onions, tomatoes }
    }

    /// Total number of ingredients.
    pub const fn len(self) -> usize {
        (self.onions + self.tomatoes) as usize
    }

    /// Whether the recipe has no ingredient (never a legal recipe).
    pub const fn is_empty(self) -> bool {
        self.len() == 0
    }

    /// The reference's `int(recipe)` sort key.
    pub const fn sort_key(self) -> u32 {
        let enc = self.onions as u32 + 4 * self.tomatoes as u32;
        if self.onions > 0 && self.tomatoes > 0 {
            enc + enc * 16
        } else {
            enc
        }
    }
}

impl PartialOrd for Recipe {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Recipe {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.sort_key()
            .cmp(&other.sort_key())
            .then(self.onions.cmp(&other.onions))
    }
}
