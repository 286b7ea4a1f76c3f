//! Positions, directions and the six actions.
//!
//! These are the reference's `Direction` and `Action` (kitchen-rules.md 1.1), kept as small `Copy`
//! enums so that a joint action is a few bytes and the step never allocates.

/// A grid cell: `x` is the column, `y` the row, growing downward.
#[derive(Copy, Clone, Debug, Eq, PartialOrd, Ord, Default)]
pub struct Pos {
    /// Column.
    pub x: u8,
    /// Row (0 at the top).
    pub y: u8,
}

impl PartialEq for Pos {
    /// Both coordinates equal, compared as one 16-bit word (the derived form compares and branches
    /// twice; object lookups compare positions in a loop).
    #[inline]
    fn eq(&self, other: &Pos) -> bool {
        self.word() == other.word()
    }
}

impl std::hash::Hash for Pos {
    /// As the derived form would (x, then y), kept by hand beside the hand-written `eq`.
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.x.hash(state);
        self.y.hash(state);
    }
}

impl Pos {
    /// Builds a position from column and row.
    pub const fn new(x: u8, y: u8) -> Pos {
        Pos { x, y }
    }

    /// Both coordinates as one 16-bit word (x in the low byte on little-endian machines); the inverse
    /// of [`Pos::from_word`].
    #[inline]
    pub(crate) fn word(self) -> u16 {
        u16::from_ne_bytes([self.x, self.y])
    }

    /// The position [`Pos::word`] made this word from.
    #[inline]
    pub(crate) fn from_word(w: u16) -> Pos {
        let [x, y] = w.to_ne_bytes();
        Pos { x, y }
    }

    /// The neighbouring cell in direction `d` (wrapping is impossible next to floor: borders are solid).
    #[inline]
    pub fn step(self, d: Direction) -> Pos {
        let (dx, dy) = d.vector();
        Pos {
            x: (self.x as i16 + dx as i16) as u8,
            y: (self.y as i16 + dy as i16) as u8,
        }
    }
}

/// A facing direction, in the reference's index order N, S, E, W.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    /// `(0, -1)`.
    North = 0,
    /// `(0, 1)`.
    South = 1,
    /// `(1, 0)`.
    East = 2,
    /// `(-1, 0)`.
    West = 3,
}

impl Direction {
    /// All four, in the reference's `INDEX_TO_DIRECTION` order.
    pub const ALL: [Direction; 4] = [
        Direction::North,
        Direction::South,
        Direction::East,
        Direction::West,
    ];

    /// The `(dx, dy)` vector of this direction.
    pub const fn vector(self) -> (i8, i8) {
        match self {
            Direction::North => (0, -1),
            Direction::South => (0, 1),
            Direction::East => (1, 0),
            Direction::West => (-1, 0),
        }
    }

    /// The direction for a unit vector, if it is one.
    pub fn from_vector(dx: i64, dy: i64) -> Option<Direction> {
        match (dx, dy) {
            (0, -1) => Some(Direction::North),
            (0, 1) => Some(Direction::South),
            (1, 0) => Some(Direction::East),
            (-1, 0) => Some(Direction::West),
            _ => None,
        }
    }

    /// The opposite direction.
    pub const fn opposite(self) -> Direction {
        match self {
            Direction::North => Direction::South,
            Direction::South => Direction::North,
            Direction::East => Direction::West,
            Direction::West => Direction::East,
        }
    }

    /// Index 0..4 in N, S, E, W order.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// One player's action, in the reference's `INDEX_TO_ACTION` order.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Action {
    /// Move or turn north.
    North = 0,
    /// Move or turn south.
    South = 1,
    /// Move or turn east.
    East = 2,
    /// Move or turn west.
    West = 3,
    /// Do nothing (`(0, 0)`).
    Stay = 4,
    /// Interact with the faced tile (`"interact"`).
    Interact = 5,
}

impl Action {
    /// All six, index order: N, S, E, W, STAY, INTERACT.
    pub const ALL: [Action; 6] = [
        Action::North,
        Action::South,
        Action::East,
        Action::West,
        Action::Stay,
        Action::Interact,
    ];

    /// The five motion actions (no interact).
    pub const MOTION: [Action; 5] = [
        Action::North,
        Action::South,
        Action::East,
        Action::West,
        Action::Stay,
    ];

    /// Index 0..6 in the reference's order.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The action at index `i` (0..6).
    pub fn from_index(i: usize) -> Option<Action> {
        Action::ALL.get(i).copied()
    }

    /// The direction this action moves or turns towards, if any.
    pub const fn direction(self) -> Option<Direction> {
        match self {
            Action::North => Some(Direction::North),
            Action::South => Some(Direction::South),
            Action::East => Some(Direction::East),
            Action::West => Some(Direction::West),
            _ => None,
        }
    }

    /// The move action for a direction.
    pub const fn from_direction(d: Direction) -> Action {
        match d {
            Direction::North => Action::North,
            Direction::South => Action::South,
            Direction::East => Action::East,
            Direction::West => Action::West,
        }
    }
}
