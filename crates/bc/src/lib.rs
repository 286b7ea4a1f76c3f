//! Behaviour cloning: an MLP policy trained to predict the action a player took from the state they
//! saw, exported as an ONNX policy file that coach's ONNX robots (and onnxruntime) load.
//!
//! # Why this crate exists
//!
//! A learned partner that plays like people is the reference project's `BC` agent
//! (human_aware_rl), trained on human-human games. coach trains its own from the same data (the
//! reference's human-trials CSV) and from its own session logs (study games, bot games), so the
//! study can pair participants with a human-like robot without Python in the loop.
//!
//! # What it owns
//!
//! - [`dataset`]: [`Dataset`], the (observation, action) examples and the Keras-style validation split.
//! - [`examples`]: examples from a decoded game: the acting player's `featurize_state` vector (the
//!   `encodings` crate) and its action index.
//! - [`model`]: [`Mlp`], the network (candle tensors on the CPU), seeded Glorot initialisation.
//! - [`train`](mod@train): [`train()`], the reference's recipe (Adam, batch 64, early stopping and
//!   learning-rate reduction on the validation loss) with per-epoch [`EpochReport`]s.
//! - [`metrics`]: held-out NLL per action, the action-frequency prior, always-stay accuracy.
//! - [`export`]: the trained layers as `policyfile::Dense` and the ONNX bytes with metadata.
//!
//! **Invariants:** pure — no I/O, no clock, no globals (the cli reads files and passes the seed);
//! the same examples, recipe and seed give byte-identical ONNX bytes (`tests/it/train.rs`).

#![warn(missing_docs)]

pub mod dataset;
pub mod examples;
pub mod export;
pub mod metrics;
pub mod model;
pub mod train;

pub use dataset::Dataset;
pub use examples::add_episode;
pub use export::{dense_layers, onnx};
pub use metrics::{always_stay_accuracy, nll, FrequencyPrior, HeldOut};
pub use model::Mlp;
pub use train::{accuracy, argmax, train, EpochReport, Recipe, Stop, Trained};

/// Why examples could not be made or a model not trained or exported.
#[derive(Debug, thiserror::Error)]
pub enum BcError {
    /// An observation of the wrong width.
    #[error("observation has {got} values; the dataset's width is {expected}")]
    Width {
        /// The dataset's width.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A NaN or infinite feature.
    #[error("example {example}: feature {feature} is not finite")]
    NotFinite {
        /// The example's index.
        example: usize,
        /// The feature's index.
        feature: usize,
    },
    /// Too few examples to hold any out.
    #[error("{examples} examples: too few to hold out a {validation_split} validation split and still train")]
    TooFewExamples {
        /// Examples given.
        examples: usize,
        /// The split asked for.
        validation_split: f64,
    },
    /// A recipe that cannot run.
    #[error("recipe: {0}")]
    Recipe(String),
    /// Layer widths that make no network.
    #[error("model shape: {0}")]
    Shape(String),
    /// The validation loss became NaN or infinite.
    #[error("training diverged at epoch {epoch} (the validation loss is not finite)")]
    Diverged {
        /// The 1-based epoch.
        epoch: usize,
    },
    /// A step of a game could not be encoded.
    #[error("step {step}, player {player}")]
    Encode {
        /// The step (row) index in the game.
        step: usize,
        /// The acting player.
        player: usize,
        /// Why.
        source: encodings::EncodeError,
    },
    /// A player index the game does not have.
    #[error("player {player}: the game has {players} players")]
    Player {
        /// The index asked for.
        player: usize,
        /// Players in the game.
        players: usize,
    },
    /// candle failed (shapes, dtypes).
    #[error("tensor")]
    Tensor(#[from] candle_core::Error),
    /// The ONNX file could not be written.
    #[error("policy file")]
    PolicyFile(#[from] policyfile::PolicyFileError),
}
