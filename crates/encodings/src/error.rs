//! The crate's one error type: every failure names what did not fit.

/// Why a state (or a kitchen, or a buffer) cannot be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The reference's encodings are defined for exactly two players (it asserts so).
    #[error("layout {layout} has {players} players; the reference's encodings support exactly 2")]
    Players {
        /// The layout's name.
        layout: String,
        /// How many players it has.
        players: usize,
    },
    /// A state does not have the two players the encoder was built for.
    #[error("players: the state has {got} players; the encodings support exactly 2")]
    StatePlayers {
        /// How many players the state has.
        got: usize,
    },
    /// A player index other than 0 or 1.
    #[error("player index {0} is not 0 or 1")]
    PlayerIndex(usize),
    /// The output buffer has the wrong length.
    #[error("output buffer holds {got} values; {expected} are needed")]
    Buffer {
        /// The length the layout of the output needs.
        expected: usize,
        /// The length passed in.
        got: usize,
    },
    /// A player is not on a floor cell of the layout (the reference asserts or raises).
    #[error("players[{player}].position: ({x}, {y}) is not a floor cell of the layout")]
    PlayerOffFloor {
        /// The player index.
        player: usize,
        /// Column.
        x: u8,
        /// Row.
        y: u8,
    },
    /// A loose object lies outside the grid.
    #[error("objects[{index}].position: ({x}, {y}) is outside the grid")]
    ObjectOffGrid {
        /// The object's index in the state's object list.
        index: usize,
        /// Column.
        x: u8,
        /// Row.
        y: u8,
    },
}
