//! Terrain tiles: what each grid character means.

/// One terrain cell. Player digits in a grid become `Floor`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Tile {
    /// `' '`: the only walkable tile.
    Floor,
    /// `X`: holds one object.
    Counter,
    /// `O`: unlimited onions.
    OnionDispenser,
    /// `T`: unlimited tomatoes.
    TomatoDispenser,
    /// `D`: unlimited dishes.
    DishDispenser,
    /// `P`: cooks one soup.
    Pot,
    /// `S`: takes soups for reward.
    Serving,
}

impl Tile {
    /// The tile for a grid character (digits are floor), or `None` for an illegal character.
    pub fn from_char(c: char) -> Option<Tile> {
        Some(match c {
            ' ' | '1'..='9' => Tile::Floor,
            'X' => Tile::Counter,
            'O' => Tile::OnionDispenser,
            'T' => Tile::TomatoDispenser,
            'D' => Tile::DishDispenser,
            'P' => Tile::Pot,
            'S' => Tile::Serving,
            _ => return None,
        })
    }

    /// The grid character of this tile.
    pub fn to_char(self) -> char {
        match self {
            Tile::Floor => ' ',
            Tile::Counter => 'X',
            Tile::OnionDispenser => 'O',
            Tile::TomatoDispenser => 'T',
            Tile::DishDispenser => 'D',
            Tile::Pot => 'P',
            Tile::Serving => 'S',
        }
    }
}
