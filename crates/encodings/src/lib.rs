//! The Python reference's two observation encodings of a kitchen state (overcooked_ai 1.1.0's
//! `OvercookedGridworld.lossless_state_encoding` and `featurize_state`), reproduced exactly.
//!
//! # Why this crate exists
//!
//! Learned partners (behaviour cloning, PPO policies exported to ONNX) read the reference's encodings
//! of a state, not the state itself. To run such a policy in coach, or to train one on coach's data,
//! the encodings must be bit-for-bit the reference's, quirks included (`docs/encodings.md` names each
//! quirk). Two consumers use this crate: the ONNX robots in `bots` and BC training in `bc`.
//!
//! # What it owns
//!
//! - [`Lossless`]: per player a `(width, height, 26)` stack of grid masks, indexed `[x][y][channel]`
//!   like numpy, player-centric, with the horizon "urgency" channel ([`lossless`] lists the channels).
//! - [`Featurizer`]: per player a vector of `2 * (num_pots * 10 + 26) + 4` values (96 for two pots),
//!   whose "closest X" features come from the reference's motion planner with `NO_COUNTERS_PARAMS`
//!   ([`featurize`] lists the features).
//! - [`Element`]: the output number type (`f32`, exact; `u8` for lossless; `i32`).
//! - [`Encoding`]: what both encoders share, for code generic over the kind ([`Kind`]).
//!
//! Both encoders are built once per kitchen and then encode any number of states without allocating,
//! into a caller's buffer. The layouts of that buffer:
//!
//! | call | length | layout |
//! |---|---|---|
//! | `encode_player(state, p, out)` | `len()` | lossless `[x][y][channel]`; featurized `[feature]` |
//! | `encode(state, out)` | `2 * len()` | `[player][...]` |
//! | `encode_batch(states, out)` | `states.len() * 2 * len()` | `[state][player][...]` |
//!
//! `shape()` is one player's array shape (`[width, height, 26]` or `[len]`); a batch's shape is
//! `[states, 2, ...shape()]`.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let text = include_str!("../../../layouts/cramped_room.layout");
//! let layout = kitchen::Layout::parse("builtin:cramped_room", "cramped_room", text)?;
//! let k = kitchen::Kitchen::new(layout)?;
//! let f = encodings::Featurizer::new(&k, 2)?;
//! let mut out = vec![0f32; 2 * f.len()];
//! f.encode(&k.start_state(), &mut out)?;
//! assert_eq!(f.len(), 96);
//! # Ok(()) }
//! ```
//!
//! # Layout
//!
//! - [`lossless`]: the grid encoding.
//! - [`featurize`]: the feature vector.
//! - [`element`]: output element types.
//! - `error`: [`EncodeError`].
//!
//! **Invariants:** no I/O, no clock, no globals; never panics on a state the kitchen accepts (a state
//! that does not fit the layout is an [`EncodeError`]); encoding allocates nothing
//! (`tests/no_alloc.rs`); the output equals the Python reference's exactly on every oracle and
//! human-trial state (`tests/it/reference.rs`, with `tests/python/encode_reference.py`).

#![warn(missing_docs)]

/// What an encoder's writes return.
pub type Encoded = Result<(), EncodeError>;

/// An encoder's public calls, the same for both (`$layout` is one player's array's layout), on
/// top of its inherent `shape`, `len` and `write` (one player, length and state checked here).
/// Invoked in the encoder's own module, which keeps `write` and `kitchen` private.
macro_rules! encoder_api {
    ($ty:ty, $kind:expr, $layout:literal) => {
        impl $ty {
            #[doc = concat!("Writes player `player`'s array (length `len()`), laid out `", $layout, "`.")]
            pub fn encode_player<E: $crate::Element>(&self, state: &kitchen::State, player: usize, out: &mut [E]) -> $crate::Encoded {
                $crate::check_len(out.len(), self.len())?;
                $crate::check_state(&self.kitchen, state, player)?;
                self.write(state, player, out)
            }

            #[doc = concat!("Writes both players' arrays into `out` (length `2 * len()`), laid out `[player]", $layout, "`.")]
            pub fn encode<E: $crate::Element>(&self, state: &kitchen::State, out: &mut [E]) -> $crate::Encoded {
                $crate::Encoding::encode_into(self, state, out)
            }

            #[doc = concat!("Encodes many states into `out` (length `states.len() * 2 * len()`), laid out `[state][player]", $layout, "`.")]
            pub fn encode_batch<E: $crate::Element>(&self, states: &[kitchen::State], out: &mut [E]) -> $crate::Encoded {
                $crate::Encoding::encode_batch_into(self, states, out)
            }
        }

        impl $crate::Encoding for $ty {
            fn kind(&self) -> $crate::Kind {
                $kind
            }
            fn player_shape(&self) -> Vec<usize> {
                self.shape().to_vec()
            }
            fn player_len(&self) -> usize {
                self.len()
            }
            fn encode_player_into<E: $crate::Element>(&self, state: &kitchen::State, player: usize, out: &mut [E]) -> $crate::Encoded {
                self.encode_player(state, player, out)
            }
        }
    };
}

pub mod element;
pub mod featurize;
pub mod lossless;

mod error;

pub use element::Element;
pub use error::EncodeError;
pub use featurize::Featurizer;
pub use lossless::Lossless;

use kitchen::{Kitchen, State};

/// The two encodings.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// `lossless_state_encoding`.
    Lossless,
    /// `featurize_state`.
    Featurized,
}

impl Kind {
    /// The name used on the command line and in JSON (`lossless`, `featurized`).
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Lossless => "lossless",
            Kind::Featurized => "featurized",
        }
    }
}

/// What both encoders offer, for code generic over the encoding.
pub trait Encoding {
    /// Which encoding this is.
    fn kind(&self) -> Kind;
    /// One player's array shape.
    fn player_shape(&self) -> Vec<usize>;
    /// Values in one player's array.
    fn player_len(&self) -> usize;
    /// The shape of `encode_batch`'s output for `states` states: `[states, 2, ...player_shape()]`.
    fn batch_shape(&self, states: usize) -> Vec<usize> {
        let mut shape = vec![states, 2];
        shape.extend(self.player_shape());
        shape
    }
    /// Writes player `player`'s array into `out` (length `player_len()`).
    fn encode_player_into<E: Element>(
        &self,
        state: &State,
        player: usize,
        out: &mut [E],
    ) -> Result<(), EncodeError>;
    /// Writes both players' arrays, `[player][...]`, into `out` (length `2 * player_len()`).
    fn encode_into<E: Element>(&self, state: &State, out: &mut [E]) -> Result<(), EncodeError> {
        let per = self.player_len();
        check_len(out.len(), 2 * per)?;
        let (a, b) = out.split_at_mut(per);
        self.encode_player_into(state, 0, a)?;
        self.encode_player_into(state, 1, b)
    }
    /// Writes `[state][player][...]` for every state into `out`.
    fn encode_batch_into<E: Element>(
        &self,
        states: &[State],
        out: &mut [E],
    ) -> Result<(), EncodeError> {
        let per = 2 * self.player_len();
        check_len(out.len(), states.len() * per)?;
        for (s, o) in states.iter().zip(out.chunks_exact_mut(per)) {
            self.encode_into(s, o)?;
        }
        Ok(())
    }
}

/// Fails unless the kitchen has exactly two players (the reference asserts so).
fn require_two_players(kitchen: &Kitchen) -> Result<(), EncodeError> {
    match kitchen.num_players() {
        2 => Ok(()),
        players => Err(EncodeError::Players {
            layout: kitchen.layout().name.clone(),
            players,
        }),
    }
}

/// Fails unless a buffer has the expected length.
fn check_len(got: usize, expected: usize) -> Result<(), EncodeError> {
    if got == expected {
        Ok(())
    } else {
        Err(EncodeError::Buffer { expected, got })
    }
}

/// Fails unless `state` fits the kitchen: two players on floor, objects inside the grid.
fn check_state(kitchen: &Kitchen, state: &State, player: usize) -> Result<(), EncodeError> {
    if state.players.len() != 2 {
        return Err(EncodeError::StatePlayers {
            got: state.players.len(),
        });
    }
    if player > 1 {
        return Err(EncodeError::PlayerIndex(player));
    }
    for (k, p) in state.players.iter().enumerate() {
        if !kitchen.is_floor(p.pos) {
            return Err(EncodeError::PlayerOffFloor {
                player: k,
                x: p.pos.x,
                y: p.pos.y,
            });
        }
    }
    for (index, o) in state.objects.iter().enumerate() {
        if o.pos.x as usize >= kitchen.width() || o.pos.y as usize >= kitchen.height() {
            return Err(EncodeError::ObjectOffGrid {
                index,
                x: o.pos.x,
                y: o.pos.y,
            });
        }
    }
    Ok(())
}
