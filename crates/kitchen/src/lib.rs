//! SKELETON lib.rs: the kitchen work replaces this with the real crate docs.
pub mod events;
pub mod geom;
pub mod kitchen;
pub mod layout;
pub mod recipe;
pub mod state;
pub mod tile;

pub use events::{Event, EventSet};
pub use geom::{Action, Direction, Pos};
pub use kitchen::{Kitchen, PotStatus, StepInfo, MAX_PLAYERS};
pub use layout::{Layout, RecipeBook, Shaping};
pub use recipe::{Ingredient, Recipe, MAX_INGREDIENTS};
pub use state::{Item, Object, Player, Soup, State};
pub use tile::Tile;

/// Any kitchen error (placeholder; the kitchen work defines the real variants).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Error(pub String);
