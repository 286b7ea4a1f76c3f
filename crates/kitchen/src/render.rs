//! ASCII frames of a state, for `coach demo` and for reading test failures.
//!
//! Each cell is three characters wide. A player is its facing arrow, its number (1-based, as in the
//! layout's digits) and what it holds (`o` onion, `t` tomato, `d` dish, `s` soup, blank for nothing):
//! `→1o`. A counter is `X` plus its object. A pot is `P`, its ingredient count and `~` while cooking
//! or `!` when ready. Below the grid come the clock, each player's holding, and each non-empty pot's
//! ingredients and cooking progress.

use std::fmt::Write;

use crate::geom::{Direction, Pos};
use crate::kitchen::{Kitchen, PotStatus};
use crate::state::{Item, State};
use crate::tile::Tile;

fn item_char(item: &Item) -> char {
    match item {
        Item::Onion => 'o',
        Item::Tomato => 't',
        Item::Dish => 'd',
        Item::Soup(_) => 's',
    }
}

fn arrow(d: Direction) -> char {
    match d {
        Direction::North => '↑',
        Direction::South => '↓',
        Direction::East => '→',
        Direction::West => '←',
    }
}

fn describe(k: &Kitchen, item: &Item) -> String {
    match item {
        Item::Soup(s) => {
            let names: Vec<&str> = s.ingredients().iter().map(|i| i.name()).collect();
            let status = match k.soup_status(s) {
                PotStatus::Ready => "ready".to_string(),
                PotStatus::Cooking => format!("cooking {}/{}", s.cooking_tick, k.cook_time(s)),
                _ => "idle".to_string(),
            };
            format!("soup [{}] {status}", names.join(", "))
        }
        other => other.name().to_string(),
    }
}

/// Draws `state` on the kitchen's grid, followed by a legend of players and pots.
pub fn render_ascii(k: &Kitchen, state: &State) -> String {
    render_ascii_numbered(k, state, 1)
}

/// [`render_ascii`] with players numbered from `first` (0 for APIs that index players from 0).
pub fn render_ascii_numbered(k: &Kitchen, state: &State, first: usize) -> String {
    let mut out = String::new();
    for y in 0..k.height() {
        for x in 0..k.width() {
            let p = Pos::new(x as u8, y as u8);
            let cell =
                if let Some((i, pl)) = state.players.iter().enumerate().find(|(_, q)| q.pos == p) {
                    let held = pl.held.as_ref().map_or(' ', item_char);
                    format!("{}{}{}", arrow(pl.facing), i + first, held)
                } else {
                    let t = k.tile(p);
                    match (t, state.object_at(p)) {
                        (Tile::Pot, Some(o)) => match &o.item {
                            Item::Soup(s) => {
                                let mark = match k.soup_status(s) {
                                    PotStatus::Ready => '!',
                                    PotStatus::Cooking => '~',
                                    _ => ' ',
                                };
                                format!("P{}{mark}", s.len)
                            }
                            other => format!("P{} ", item_char(other)),
                        },
                        (_, Some(o)) => format!("{}{} ", t.to_char(), item_char(&o.item)),
                        (Tile::Floor, None) => "   ".to_string(),
                        (_, None) => format!("{}  ", t.to_char()),
                    }
                };
            out.push_str(&cell);
        }
        out.push('\n');
    }
    let _ = writeln!(out, "timestep {}", state.timestep);
    for (i, pl) in state.players.iter().enumerate() {
        let held = pl
            .held
            .as_ref()
            .map_or("nothing".to_string(), |it| describe(k, it));
        let _ = writeln!(
            out,
            "player {} at ({}, {}) facing {:?}, holding {held}",
            i + first,
            pl.pos.x,
            pl.pos.y,
            pl.facing
        );
    }
    for &pot in k.positions(Tile::Pot) {
        if let Some(o) = state.object_at(pot) {
            let _ = writeln!(out, "pot ({}, {}): {}", pot.x, pot.y, describe(k, &o.item));
        }
    }
    out
}
