//! Model cards: a JSON file beside each shipped policy (`models/<name>.json`) that says what the
//! model is, how it was made, and what it scores, so a user can trust a partner without retraining it.
//!
//! # Why this crate exists
//!
//! The partners in `models/` are only useful with their provenance and figures attached (the field's
//! shared checkpoints come with neither). A card is typed data ([`ModelCard`]) that `coach model-card
//! make` fills from measurements, never by hand, and that a test recomputes (`coach model-card
//! check`), so a card that lies fails CI.
//!
//! # What it owns
//!
//! - [`card`](mod@card): the card's types, read and written as JSON ([`ModelCard::from_json`],
//!   [`ModelCard::to_json`]); schema version [`SCHEMA`], changed only by adding optional fields.
//! - [`check`]: the comparisons of recomputed figures with a card's, within its stated
//!   [`Tolerance`], as a list of [`Mismatch`]es.
//! - [`table`]: the markdown table of every card (`models/README.md`).
//! - [`sha256_hex`]: the hash every card states of its model and data files.
//!
//! **Invariants:** pure: no I/O, no clock (the cli reads the files and plays the games).

#![warn(missing_docs)]

pub mod card;
pub mod check;
pub mod table;

pub use card::{
    Data, DataFile, Dynamics, Encoding, Figures, HeldOut, Kind, MadeBy, ModelCard, Pairing, Play,
    Tolerance, SCHEMA,
};
pub use check::{compare, Mismatch};
pub use table::table;

use sha2::{Digest, Sha256};

/// The lowercase hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Why a card could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CardError {
    /// Not JSON, or not a card (the path of the offending field and why).
    #[error("{path}: {why}")]
    Json {
        /// Where in the card (e.g. `figures.play.episodes`, or the line and column).
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A schema version this reader does not know.
    #[error("schema {got}: this coach reads model cards of schema {SCHEMA}")]
    Schema {
        /// The card's version.
        got: u32,
    },
}
