//! The grid rules of a layout (kitchen-rules.md 2.1, the reference's `_assert_valid_grid`), checked in the
//! reference's order: ragged rows, borders, player digits, illegal characters, required tiles. One check is
//! added, a 3x3 minimum, for a clearer message; it rejects nothing the reference accepts (a smaller grid has
//! no cell for a player inside its border).

use super::parse::Ctx;
use crate::geom::Pos;
use crate::layout::LayoutError;
use crate::pyliteral::{Loc, PyValue, Spanned};
use crate::tile::Tile;

/// Width, height, row-major tiles and start cells.
pub(super) type Grid = (usize, usize, Vec<Tile>, Vec<Pos>);

/// One stripped grid row: its cells and their source locations, plus where the row starts.
struct Row {
    cells: Vec<char>,
    locs: Vec<Loc>,
    at: Loc,
}

/// The reference's `_assert_valid_grid` on the stripped rows, with each error at its cell.
pub(super) fn parse_grid(cx: &Ctx, grid: &Spanned) -> Result<Grid, LayoutError> {
    let PyValue::Str(text) = &grid.value else {
        return Err(cx.err(
            grid.loc,
            format!("grid must be a string, found {}", grid.value.kind()),
        ));
    };
    // The reference: `[row.strip() for row in grid.split("\n")]`.
    let mut rows = Vec::new();
    let mut cur: Vec<(char, Loc)> = Vec::new();
    let mut row_at = grid.char_loc(0);
    let chars: Vec<char> = text.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        if c == '\n' {
            rows.push(strip_row(std::mem::take(&mut cur), row_at));
            row_at = grid.char_loc(i + 1);
            if i + 1 >= chars.len() {
                row_at = grid.char_loc(i);
            }
        } else {
            cur.push((c, grid.char_loc(i)));
        }
    }
    rows.push(strip_row(cur, row_at));

    let height = rows.len();
    let width = rows[0].cells.len();
    if width == 0 {
        return Err(cx.err(rows[0].at, "grid row 1 is empty"));
    }
    if let Some((y, row)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.cells.len() != width)
    {
        return Err(cx.err(
            row.at,
            format!(
                "grid row {} has {} cells, expected {width} (rows must all be as wide as row 1)",
                y + 1,
                row.cells.len()
            ),
        ));
    }
    if width < 3 || height < 3 {
        return Err(cx.err(
            grid.loc,
            format!(
                "grid is {width}x{height}; a kitchen needs at least 3x3 (a border around floor)"
            ),
        ));
    }
    if width > u8::MAX as usize || height > u8::MAX as usize {
        return Err(cx.err(
            grid.loc,
            format!("grid is {width}x{height}; at most 255x255 is supported"),
        ));
    }
    let at = |x: usize, y: usize| rows[y].locs[x];
    let cell = |x: usize, y: usize| rows[y].cells[x];

    // Borders, in the reference's order: left and right per row, then top and bottom per column.
    let border_ok = |c: char| "XOPDST".contains(c);
    let mut border = Vec::new();
    for y in 0..height {
        border.push((0, y, "left"));
        border.push((width - 1, y, "right"));
    }
    for x in 0..width {
        border.push((x, 0, "top"));
        border.push((x, height - 1, "bottom"));
    }
    for (x, y, side) in border {
        if !border_ok(cell(x, y)) {
            return Err(cx.err(
                at(x, y),
                format!(
                    "grid cell (x={x}, y={y}) on the {side} border is {:?}; border cells must be one of X O P D S T",
                    cell(x, y)
                ),
            ));
        }
    }

    // Player digits: exactly 1..n, each once.
    let digits: Vec<(u32, usize, usize)> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .filter_map(|(x, y)| {
            cell(x, y)
                .to_digit(10)
                .filter(|d| *d >= 1)
                .map(|d| (d, x, y))
        })
        .collect();
    if digits.is_empty() {
        return Err(cx.err(
            grid.loc,
            "grid has no players: mark start cells with digits 1..n",
        ));
    }
    let n = digits.len() as u32;
    let mut seen = [false; 10];
    let mut start = vec![Pos::new(0, 0); digits.len()];
    for &(d, x, y) in &digits {
        if d > n || seen[d as usize] {
            let found: Vec<String> = digits.iter().map(|(d, _, _)| d.to_string()).collect();
            return Err(cx.err(
                at(x, y),
                format!(
                    "player digits must be exactly 1..{n}, each once; found {} (this '{d}' is {})",
                    found.join(", "),
                    if d > n { "out of range" } else { "a repeat" }
                ),
            ));
        }
        seen[d as usize] = true;
        start[d as usize - 1] = Pos::new(x as u8, y as u8);
    }

    let mut tiles = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let c = cell(x, y);
            match Tile::from_char(c) {
                Some(t) if c != '0' => tiles.push(t),
                _ => {
                    return Err(cx.err(
                        at(x, y),
                        format!("grid cell (x={x}, y={y}) is {c:?}, which is not a tile (X O T P D S, space, digits 1-9)"),
                    ))
                }
            }
        }
    }
    let count = |t: Tile| tiles.iter().filter(|&&u| u == t).count();
    for (tile, what) in [
        (Tile::DishDispenser, "'D' (dish dispenser)"),
        (Tile::Serving, "'S' (serving counter)"),
        (Tile::Pot, "'P' (pot)"),
    ] {
        if count(tile) == 0 {
            return Err(cx.err(
                grid.loc,
                format!("grid has no {what}; it needs at least one"),
            ));
        }
    }
    if count(Tile::OnionDispenser) + count(Tile::TomatoDispenser) == 0 {
        return Err(cx.err(
            grid.loc,
            "grid has no ingredient dispenser: it needs at least one 'O' or 'T'",
        ));
    }
    Ok((width, height, tiles, start))
}

/// Python's `str.isspace`: Unicode whitespace plus the four ASCII separators \x1c-\x1f.
fn py_space(c: char) -> bool {
    c.is_whitespace() || ('\x1c'..='\x1f').contains(&c)
}

fn strip_row(cells: Vec<(char, Loc)>, at: Loc) -> Row {
    let first = cells.iter().position(|(c, _)| !py_space(*c));
    let Some(first) = first else {
        return Row {
            cells: Vec::new(),
            locs: Vec::new(),
            at,
        };
    };
    let last = cells
        .iter()
        .rposition(|(c, _)| !c.is_whitespace())
        .unwrap_or(first);
    let kept = &cells[first..=last];
    Row {
        cells: kept.iter().map(|(c, _)| *c).collect(),
        locs: kept.iter().map(|(_, l)| *l).collect(),
        at: kept[0].1,
    }
}
