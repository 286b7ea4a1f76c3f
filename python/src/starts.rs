//! Random start states (the reference's `start_state_fn` idea, `get_random_start_state_fn`): the
//! layout's start state with every player moved to a distinct floor cell, facing a random way, and
//! optionally random objects (soups in pots, things in hands, things on counters), all drawn from a
//! seeded RNG. The kitchen's rules are not copied here: only states the engine itself can reach are
//! built (soups of onions, cook times from the engine).

use bots::AgentRng;
use kitchen::{Direction, Ingredient, Item, Kitchen, Object, Soup, State, Tile};
use rand::Rng as _;

/// How a game starts.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Start {
    /// The layout's start state.
    Fixed,
    /// Players on distinct random floor cells, random facings; objects and orders as the layout's.
    RandomPositions,
    /// As `RandomPositions`, plus random objects, each kind drawn with probability `p` (the
    /// reference's `rnd_obj_prob_thresh`).
    RandomObjects(f64),
}

/// The object probability of `"random_objects"` without a `:P` suffix.
const DEFAULT_OBJECT_P: f64 = 0.5;

impl Start {
    /// Reads `"fixed"`, `"random"` (positions and facings) or `"random_objects"` /
    /// `"random_objects:P"` (positions, facings and objects with probability `P` in (0, 1]).
    pub fn parse(name: &str) -> Result<Start, String> {
        let bad = || {
            format!(
                "start: {name:?} (expected \"fixed\", \"random\", \"random_objects\" or \
                 \"random_objects:P\" with 0 < P <= 1)"
            )
        };
        match name {
            "fixed" => Ok(Start::Fixed),
            "random" => Ok(Start::RandomPositions),
            "random_objects" => Ok(Start::RandomObjects(DEFAULT_OBJECT_P)),
            other => {
                let p: f64 = other
                    .strip_prefix("random_objects:")
                    .and_then(|p| p.parse().ok())
                    .ok_or_else(bad)?;
                if p > 0.0 && p <= 1.0 {
                    Ok(Start::RandomObjects(p))
                } else {
                    Err(bad())
                }
            }
        }
    }
}

/// Resets `state` to `start` of `engine`, drawing from `rng` for a random start.
pub fn reset(engine: &Kitchen, state: &mut State, start: Start, rng: &mut AgentRng) {
    engine.reset(state);
    if start == Start::Fixed {
        return;
    }
    let floor = engine.positions(Tile::Floor);
    if floor.len() < state.players.len() {
        return;
    }
    let n = state.players.len();
    for i in 0..n {
        // Rejection sampling over the floor cells: at most a handful of players, so it ends fast.
        let pos = loop {
            let p = floor[rng.gen_range(0..floor.len())];
            if state.players[..i].iter().all(|q| q.pos != p) {
                break p;
            }
        };
        state.players[i].pos = pos;
        state.players[i].facing = Direction::ALL[rng.gen_range(0..4)];
    }
    if let Start::RandomObjects(p) = start {
        objects(engine, state, p, rng);
    }
}

/// A soup of `n` onions, idle (`cooking_tick` -1), cooking from tick 0, or finished.
fn onion_soup(engine: &Kitchen, n: usize, tick: Tick) -> Soup {
    let mut soup = Soup::new(&[Ingredient::Onion; 3][..n.min(3)], -1);
    soup.cooking_tick = match tick {
        Tick::Idle => -1,
        Tick::Started => 0,
        Tick::Done => engine.cook_time(&soup) as i32,
    };
    soup
}

/// Where a random soup's clock stands.
#[derive(Copy, Clone)]
enum Tick {
    Idle,
    Started,
    Done,
}

/// Adds random objects as the reference's `start_state_fn` does, plus things on counters:
/// - each empty pot, with probability `p`, holds 1 or 2 onions, cooking with probability `p`;
/// - each player, with probability `p`, holds a dish (0.2), an onion (0.6) or a finished soup of 1
///   to 3 onions (0.2);
/// - each empty counter, with probability `p / 4`, holds an onion or a dish (even odds).
fn objects(engine: &Kitchen, state: &mut State, p: f64, rng: &mut AgentRng) {
    for &pot in engine.positions(Tile::Pot) {
        if state.object_at(pot).is_some() || rng.gen::<f64>() >= p {
            continue;
        }
        let n = rng.gen_range(1..3);
        let tick = if rng.gen::<f64>() < p {
            Tick::Started
        } else {
            Tick::Idle
        };
        let item = Item::Soup(onion_soup(engine, n, tick));
        state.objects.push(Object { pos: pot, item });
    }
    for i in 0..state.players.len() {
        if rng.gen::<f64>() >= p {
            continue;
        }
        let u: f64 = rng.gen();
        let item = if u < 0.2 {
            Item::Dish
        } else if u < 0.8 {
            Item::Onion
        } else {
            Item::Soup(onion_soup(engine, rng.gen_range(1..4), Tick::Done))
        };
        state.players[i].held = Some(item);
    }
    for &c in engine.positions(Tile::Counter) {
        if state.object_at(c).is_some() || rng.gen::<f64>() >= p / 4.0 {
            continue;
        }
        let item = if rng.gen::<bool>() {
            Item::Onion
        } else {
            Item::Dish
        };
        state.objects.push(Object { pos: c, item });
    }
}
