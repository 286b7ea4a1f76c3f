//! The reference's JSON forms: `OvercookedState.to_dict()` states, actions and joint actions
//! (kitchen-rules.md 3.1), written exactly and read leniently.
//!
//! Writing reproduces the reference byte for byte once printed (field names and order, object
//! insertion order, orders as sorted ingredient names). Reading accepts what the reference's
//! `from_dict` accepts (no `timestep`, legacy `"state": [ingredient, n, time]` soups, unknown keys) but
//! also checks the state against the layout, naming the offending field on failure.

use serde_json::{json, Map, Value};

pub mod view;

use crate::geom::{Action, Direction, Pos};
use crate::kitchen::Kitchen;
use crate::recipe::{Ingredient, Recipe};
use crate::state::{Item, Object, Player, Soup, State};
use crate::tile::Tile;
use crate::Error;

/// Largest magnitude written as a JSON integer (2^53: every whole `f64` below it is exact).
const MAX_EXACT: f64 = 9_007_199_254_740_992.0;

/// A number as coach writes it everywhere: integral values as integers and others as floats, like the
/// reference's JSON; non-finite values, which JSON cannot hold, as the strings `"inf"`, `"-inf"` and
/// `"nan"` (a layout with `order_bonus = inf` pays an infinite reward). [`number_from_json`] reads
/// them back.
pub fn number_to_json(x: f64) -> Value {
    if let Some(name) = non_finite_name(x) {
        Value::from(name)
    } else if x.fract() == 0.0 && x.abs() < MAX_EXACT {
        Value::from(x as i64)
    } else {
        Value::from(x)
    }
}

/// The string [`number_to_json`] writes for a non-finite `x`, or `None` when `x` is finite.
fn non_finite_name(x: f64) -> Option<&'static str> {
    if x.is_nan() {
        Some("nan")
    } else if x.is_infinite() {
        Some(if x > 0.0 { "inf" } else { "-inf" })
    } else {
        None
    }
}

/// The non-finite number a string written by [`number_to_json`] stands for (`"inf"`, `"-inf"`, `"nan"`).
pub fn non_finite_from_name(name: &str) -> Option<f64> {
    match name {
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        "nan" => Some(f64::NAN),
        _ => None,
    }
}

/// Reads a number written by [`number_to_json`]: a JSON number or one of the non-finite strings.
pub fn number_from_json(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => non_finite_from_name(s),
        _ => None,
    }
}

/// An action as `[dx, dy]` (stay is `[0, 0]`) or `"interact"`.
pub fn action_to_json(a: Action) -> Value {
    match a {
        Action::Interact => Value::from("interact"),
        Action::Stay => json!([0, 0]),
        _ => {
            let (dx, dy) = a.direction().map_or((0, 0), Direction::vector);
            json!([dx, dy])
        }
    }
}

/// Reads `[dx, dy]` or `"interact"` (any letter case, as the human-trials data writes `"INTERACT"`).
pub fn action_from_json(v: &Value) -> Result<Action, Error> {
    match v {
        Value::String(s) if s.eq_ignore_ascii_case("interact") => Ok(Action::Interact),
        Value::Array(xs) if xs.len() == 2 => {
            let d = (xs[0].as_i64(), xs[1].as_i64());
            match d {
                (Some(0), Some(0)) => Ok(Action::Stay),
                (Some(dx), Some(dy)) => Direction::from_vector(dx, dy)
                    .map(Action::from_direction)
                    .ok_or_else(|| Error::invalid("", format!("unknown action {v}"))),
                _ => Err(Error::invalid("", format!("unknown action {v}"))),
            }
        }
        _ => Err(Error::invalid("", format!("unknown action {v}"))),
    }
}

/// A joint action as a JSON array, one action per player.
pub fn joint_action_to_json(joint: &[Action]) -> Value {
    Value::Array(joint.iter().map(|a| action_to_json(*a)).collect())
}

/// Reads a joint action for `players` players; errors name the player index (`[1]: unknown ...`).
pub fn joint_action_from_json(v: &Value, players: usize) -> Result<Vec<Action>, Error> {
    let xs = v.as_array().ok_or_else(|| {
        Error::invalid("", format!("expected a list of {players} actions, got {v}"))
    })?;
    if xs.len() != players {
        return Err(Error::invalid(
            "",
            format!("{} actions for {players} players", xs.len()),
        ));
    }
    xs.iter()
        .enumerate()
        .map(|(i, a)| action_from_json(a).map_err(|e| e.within(&format!("[{i}]"))))
        .collect()
}

/// A recipe as `{"ingredients": [sorted names]}`.
pub fn recipe_to_json(r: Recipe) -> Value {
    let mut names = Vec::with_capacity(r.len());
    names.extend(std::iter::repeat_n("onion", r.onions as usize));
    names.extend(std::iter::repeat_n("tomato", r.tomatoes as usize));
    json!({ "ingredients": names })
}

/// A short label for messages, e.g. `[onion, onion, tomato]`.
pub fn recipe_label(r: Recipe) -> String {
    let mut names = Vec::with_capacity(r.len());
    names.extend(std::iter::repeat_n("onion", r.onions as usize));
    names.extend(std::iter::repeat_n("tomato", r.tomatoes as usize));
    format!("[{}]", names.join(", "))
}

/// Reads `{"ingredients": [...]}` in any ingredient order, with at most `max` ingredients.
pub fn recipe_from_json(v: &Value, max: usize) -> Result<Recipe, Error> {
    let list = v
        .get("ingredients")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::invalid("ingredients", "missing list of ingredient names"))?;
    let (mut onions, mut tomatoes) = (0u8, 0u8);
    for (k, ing) in list.iter().enumerate() {
        match ing.as_str() {
            Some("onion") => onions += 1,
            Some("tomato") => tomatoes += 1,
            _ => {
                return Err(Error::invalid(
                    format!("ingredients[{k}]"),
                    format!("unknown ingredient {ing}"),
                ))
            }
        }
        if k >= max {
            return Err(Error::invalid(
                "ingredients",
                format!("more than {max} ingredients"),
            ));
        }
    }
    if list.is_empty() {
        return Err(Error::invalid(
            "ingredients",
            "a recipe needs at least one ingredient",
        ));
    }
    Ok(Recipe::new(onions, tomatoes))
}

fn pos_json(p: Pos) -> Value {
    json!([p.x, p.y])
}

impl Kitchen {
    /// The reference's `to_dict()` form of `state`.
    pub fn state_to_json(&self, state: &State) -> Value {
        let players: Vec<Value> = state
            .players
            .iter()
            .map(|p| {
                let (dx, dy) = p.facing.vector();
                json!({
                    "position": pos_json(p.pos),
                    "orientation": [dx, dy],
                    "held_object": p.held.as_ref().map_or(Value::Null, |it| self.item_to_json(it, p.pos)),
                })
            })
            .collect();
        let objects: Vec<Value> = state
            .objects
            .iter()
            .map(|o| self.item_to_json(&o.item, o.pos))
            .collect();
        let all: &[Recipe] = if state.all_orders.is_empty() {
            self.all_recipes()
        } else {
            &state.all_orders
        };
        json!({
            "players": players,
            "objects": objects,
            "bonus_orders": sorted(&state.bonus_orders).into_iter().map(recipe_to_json).collect::<Vec<_>>(),
            "all_orders": sorted(all).into_iter().map(recipe_to_json).collect::<Vec<_>>(),
            "timestep": state.timestep,
        })
    }

    /// One object (loose or held) at `pos` in `to_dict` form.
    pub fn item_to_json(&self, item: &Item, pos: Pos) -> Value {
        match item {
            Item::Soup(soup) => self.soup_to_json(soup, pos),
            other => json!({ "name": other.name(), "position": pos_json(pos) }),
        }
    }

    /// A soup at `pos` in `to_dict` form (`cook_time` is -1 while idle).
    pub fn soup_to_json(&self, soup: &Soup, pos: Pos) -> Value {
        let ingredients: Vec<Value> = soup
            .ingredients()
            .iter()
            .map(|i| json!({ "name": i.name(), "position": pos_json(pos) }))
            .collect();
        let idle = soup.is_idle();
        let ready = self.is_ready(soup);
        json!({
            "name": "soup",
            "position": pos_json(pos),
            "_ingredients": ingredients,
            "cooking_tick": soup.cooking_tick,
            "is_cooking": !idle && !ready,
            "is_ready": ready,
            "is_idle": idle,
            "cook_time": if idle { -1 } else { self.cook_time(soup) as i64 },
            "_cooking_tick": soup.cooking_tick,
        })
    }

    /// Reads a state in `to_dict` form and checks it against this layout: players on distinct floor
    /// cells, held objects at their holder, loose objects on distinct counters or pots (only soups in
    /// pots), at most the maximum ingredients, bonus orders a duplicate-free subset of all orders.
    /// An empty `all_orders` is read as every recipe. A soup's stored `cook_time` is ignored: cook
    /// times always come from the recipe book (the reference drops it at the next step too).
    pub fn state_from_json(&self, v: &Value) -> Result<State, Error> {
        let obj = v
            .as_object()
            .ok_or_else(|| Error::invalid("", "a state must be a JSON object"))?;
        let players_v = list_field(obj, "players", true)?;
        if players_v.len() != self.num_players() {
            return Err(Error::invalid(
                "players",
                format!(
                    "layout {} has {} players, the state has {}",
                    self.layout().name,
                    self.num_players(),
                    players_v.len()
                ),
            ));
        }
        let mut players = Vec::with_capacity(crate::MAX_PLAYERS);
        for (i, pv) in players_v.iter().enumerate() {
            let p = self
                .player_from_json(pv)
                .map_err(|e| e.within(&format!("players[{i}]")))?;
            if let Some(j) = players.iter().position(|q: &Player| q.pos == p.pos) {
                return Err(Error::invalid(
                    format!("players[{i}].position"),
                    format!("same cell as players[{j}]"),
                ));
            }
            players.push(p);
        }
        let objects_v = list_field(obj, "objects", false)?;
        let mut objects: Vec<Object> =
            Vec::with_capacity(self.object_capacity().max(objects_v.len()));
        for (k, ov) in objects_v.iter().enumerate() {
            let field = format!("objects[{k}]");
            let (pos, item) = self.item_from_json(ov).map_err(|e| e.within(&field))?;
            let here = self.tile(pos);
            let ok = match (&item, here) {
                (Item::Soup(_), Tile::Pot) | (_, Tile::Counter) => true,
                (_, Tile::Pot) => {
                    return Err(Error::invalid(
                        format!("{field}.position"),
                        format!("a pot holds only soup, not {}", item.name()),
                    ))
                }
                _ => false,
            };
            if !ok {
                return Err(Error::invalid(
                    format!("{field}.position"),
                    format!("({}, {}) is {:?}, not a counter or pot", pos.x, pos.y, here),
                ));
            }
            if let Some(j) = objects.iter().position(|o| o.pos == pos) {
                return Err(Error::invalid(
                    format!("{field}.position"),
                    format!("same cell as objects[{j}]"),
                ));
            }
            objects.push(Object { pos, item });
        }
        let max = self.max_ingredients();
        let bonus = self.orders_from_json(obj, "bonus_orders", max)?;
        let mut all = self.orders_from_json(obj, "all_orders", max)?;
        if all.is_empty() {
            all = self.all_recipes().to_vec();
        }
        if let Some(r) = bonus.iter().find(|r| !all.contains(r)) {
            return Err(Error::invalid(
                "bonus_orders",
                format!("{} is not in all_orders", recipe_label(*r)),
            ));
        }
        let timestep = match obj.get("timestep") {
            None | Some(Value::Null) => 0,
            Some(t) => t
                .as_u64()
                .and_then(|t| u32::try_from(t).ok())
                .ok_or_else(|| Error::invalid("timestep", format!("expected a count, got {t}")))?,
        };
        Ok(State {
            players,
            objects,
            bonus_orders: bonus,
            all_orders: all,
            timestep,
        })
    }

    fn orders_from_json(
        &self,
        obj: &Map<String, Value>,
        key: &str,
        max: usize,
    ) -> Result<Vec<Recipe>, Error> {
        let list = list_field(obj, key, false)?;
        let mut out: Vec<Recipe> = Vec::with_capacity(list.len());
        for (k, r) in list.iter().enumerate() {
            let field = format!("{key}[{k}]");
            let r = recipe_from_json(r, max).map_err(|e| e.within(&field))?;
            if out.contains(&r) {
                return Err(Error::invalid(
                    field,
                    format!("duplicate order {}", recipe_label(r)),
                ));
            }
            out.push(r);
        }
        out.sort();
        Ok(out)
    }

    fn player_from_json(&self, v: &Value) -> Result<Player, Error> {
        let pos = self
            .pos_from_json(v.get("position"))
            .map_err(|e| e.within("position"))?;
        if !self.is_floor(pos) {
            return Err(Error::invalid(
                "position",
                format!("({}, {}) is {:?}, not floor", pos.x, pos.y, self.tile(pos)),
            ));
        }
        let o = v.get("orientation");
        let facing = o
            .and_then(Value::as_array)
            .filter(|xs| xs.len() == 2)
            .and_then(|xs| Direction::from_vector(xs[0].as_i64()?, xs[1].as_i64()?))
            .ok_or_else(|| {
                Error::invalid(
                    "orientation",
                    format!(
                        "expected one of [0,-1] [0,1] [1,0] [-1,0], got {}",
                        o.unwrap_or(&Value::Null)
                    ),
                )
            })?;
        let held = match v.get("held_object") {
            None | Some(Value::Null) => None,
            Some(h) => {
                let (hp, item) = self
                    .item_from_json(h)
                    .map_err(|e| e.within("held_object"))?;
                if hp != pos {
                    return Err(Error::invalid(
                        "held_object.position",
                        format!(
                            "({}, {}) differs from the holder's ({}, {})",
                            hp.x, hp.y, pos.x, pos.y
                        ),
                    ));
                }
                Some(item)
            }
        };
        Ok(Player { pos, facing, held })
    }

    fn pos_from_json(&self, v: Option<&Value>) -> Result<Pos, Error> {
        let bad = || {
            Error::invalid(
                "",
                format!(
                    "expected [x, y] inside the {}x{} grid, got {}",
                    self.width(),
                    self.height(),
                    v.unwrap_or(&Value::Null)
                ),
            )
        };
        let xs = v
            .and_then(Value::as_array)
            .filter(|xs| xs.len() == 2)
            .ok_or_else(bad)?;
        let x = xs[0]
            .as_u64()
            .filter(|x| (*x as usize) < self.width())
            .ok_or_else(bad)?;
        let y = xs[1]
            .as_u64()
            .filter(|y| (*y as usize) < self.height())
            .ok_or_else(bad)?;
        Ok(Pos::new(x as u8, y as u8))
    }

    /// One object dict: its position and what it is.
    fn item_from_json(&self, v: &Value) -> Result<(Pos, Item), Error> {
        if !v.is_object() {
            return Err(Error::invalid(
                "",
                format!("expected an object dict, got {v}"),
            ));
        }
        let pos = self
            .pos_from_json(v.get("position"))
            .map_err(|e| e.within("position"))?;
        let name = v.get("name").and_then(Value::as_str);
        let item = match name {
            Some("onion") => Item::Onion,
            Some("tomato") => Item::Tomato,
            Some("dish") => Item::Dish,
            Some("soup") => Item::Soup(self.soup_from_json(v)?),
            _ => {
                return Err(Error::invalid(
                    "name",
                    format!("unknown object {}", v.get("name").unwrap_or(&Value::Null)),
                ))
            }
        };
        Ok((pos, item))
    }

    /// A soup dict, current (`_ingredients`, `cooking_tick`) or legacy (`state`).
    fn soup_from_json(&self, v: &Value) -> Result<Soup, Error> {
        let max = self.max_ingredients();
        let mut soup = Soup::empty();
        if let Some(legacy) = v.get("state") {
            // [ingredient, n, time]: time 0 is idle, time >= 20 means finished.
            let bad = || {
                Error::invalid(
                    "state",
                    format!("expected [ingredient, n, time], got {legacy}"),
                )
            };
            let xs = legacy
                .as_array()
                .filter(|xs| xs.len() == 3)
                .ok_or_else(bad)?;
            let ing = match xs[0].as_str() {
                Some("onion") => Ingredient::Onion,
                Some("tomato") => Ingredient::Tomato,
                _ => return Err(bad()),
            };
            let n = xs[1].as_u64().ok_or_else(bad)? as usize;
            let time = xs[2].as_i64().ok_or_else(bad)?;
            if n > max {
                return Err(Error::invalid(
                    "state",
                    format!("{n} ingredients (at most {max})"),
                ));
            }
            for _ in 0..n {
                soup.ingredients[soup.len as usize] = ing;
                soup.len += 1;
            }
            soup.cooking_tick = if time == 0 { -1 } else { time as i32 };
            if soup.cooking_tick >= 0 && n == 0 {
                return Err(Error::invalid("state", "an empty soup cannot be cooking"));
            }
            if time >= 20 {
                soup.cooking_tick = self.cook_time(&soup) as i32;
            }
            return Ok(soup);
        }
        let ings = v
            .get("_ingredients")
            .and_then(Value::as_array)
            .ok_or_else(|| Error::invalid("_ingredients", "missing list of ingredient dicts"))?;
        if ings.len() > max {
            return Err(Error::invalid(
                "_ingredients",
                format!("{} ingredients (at most {max})", ings.len()),
            ));
        }
        for (k, iv) in ings.iter().enumerate() {
            soup.ingredients[k] = match iv.get("name").and_then(Value::as_str) {
                Some("onion") => Ingredient::Onion,
                Some("tomato") => Ingredient::Tomato,
                _ => {
                    return Err(Error::invalid(
                        format!("_ingredients[{k}].name"),
                        format!(
                            "unknown ingredient {}",
                            iv.get("name").unwrap_or(&Value::Null)
                        ),
                    ))
                }
            };
            soup.len += 1;
        }
        // The reference reads `cooking_tick` (default -1); `_cooking_tick` is a copy for the demo.
        soup.cooking_tick = match v.get("cooking_tick") {
            None | Some(Value::Null) => -1,
            Some(t) => t
                .as_i64()
                .filter(|t| *t >= -1 && *t < i32::MAX as i64)
                .ok_or_else(|| {
                    Error::invalid(
                        "cooking_tick",
                        format!("expected -1 or a tick count, got {t}"),
                    )
                })? as i32,
        };
        if soup.cooking_tick >= 0 && soup.len == 0 {
            return Err(Error::invalid(
                "cooking_tick",
                "an empty soup cannot be cooking",
            ));
        }
        Ok(soup)
    }
}

fn sorted(rs: &[Recipe]) -> Vec<Recipe> {
    let mut v = rs.to_vec();
    v.sort();
    v
}

/// The list at `key`; absent is an empty list unless `required`.
fn list_field<'a>(
    obj: &'a Map<String, Value>,
    key: &str,
    required: bool,
) -> Result<&'a [Value], Error> {
    match obj.get(key) {
        Some(Value::Array(xs)) => Ok(xs),
        None | Some(Value::Null) if !required => Ok(&[]),
        None => Err(Error::invalid(key, "missing")),
        Some(other) => Err(Error::invalid(key, format!("expected a list, got {other}"))),
    }
}
