//! An exact, fast, I/O-free reimplementation of the Overcooked-AI kitchen (`overcooked_ai` master,
//! `OvercookedGridworld`), checked step by step against recordings of the Python reference.
//!
//! The rules it implements are written down in `../shared/reference/kitchen-rules.md` (section numbers
//! in comments refer to that file). A [`Kitchen`] is a layout compiled into lookup tables; a [`State`] is
//! plain data; [`Kitchen::step`] advances a state in place by one joint action, writes per-agent rewards
//! and events into a reused [`StepInfo`], and never allocates.
//!
//! # Layout
//!
//! - [`geom`]: positions, the four directions and the six actions, in the reference's index order.
//! - [`tile`]: terrain tiles and their grid characters.
//! - [`recipe`]: ingredients and recipes with the reference's sort order.
//! - [`state`]: the dynamic game state (players, loose objects in insertion order, orders, clock).
//! - [`events`]: the reference's 25 event types and a per-agent bitset of them.
//! - [`layout`]: a parsed `.layout` file (terrain, orders, shaping constants, resolved recipe book).
//! - [`pyliteral`]: the Python-literal parser `.layout` files need.
//! - [`kitchen`]: the compiled kitchen and the step function (interacts, movement, cooking, rewards).
//! - [`json`]: the reference's `to_dict` state form, actions and joint actions, both ways.
//! - [`render`]: ASCII frames of a state, for the terminal demo and debugging.
//!
//! **Invariants:** the crate does no I/O, keeps no global state and uses no clock; `step` does not
//! allocate for states built by [`Kitchen::start_state`], [`Kitchen::reset`] or
//! [`Kitchen::state_from_json`] (their object lists have room for every counter and pot).

#![warn(missing_docs)]

pub mod events;
pub mod geom;
pub mod json;
pub mod kitchen;
pub mod layout;
pub mod pyliteral;
pub mod recipe;
pub mod render;
pub mod state;
pub mod tile;

mod error;
mod interact;

pub use error::Error;
pub use events::{Event, EventSet};
pub use geom::{Action, Direction, Pos};
pub use json::{
    action_from_json, action_to_json, joint_action_from_json, joint_action_to_json,
    number_from_json, number_to_json,
};
pub use kitchen::{Kitchen, PotStatus, StepInfo, MAX_PLAYERS};
pub use layout::{Layout, RecipeBook, Shaping};
pub use recipe::{Ingredient, Recipe, MAX_INGREDIENTS};
pub use render::{render_ascii, render_ascii_numbered};
pub use state::{Item, Object, Player, Soup, State};
pub use tile::Tile;
