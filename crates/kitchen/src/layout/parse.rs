//! `Layout::parse`: from `.layout` text to a validated [`Layout`] (kitchen-rules.md 2.1 and 1.7).
//!
//! The rules are the reference's `OvercookedGridworld.from_layout_name` + `_assert_valid_grid` +
//! `Recipe.configure`, with two deliberate differences: the recipe book is resolved per layout (the
//! reference configures one process-wide `Recipe` class), and keys the reference silently ignores are
//! accepted but named in `Layout::warnings`. Every error carries the origin and, when it has one place, the
//! line and column of the offending value (or grid cell).
//!
//! This file reads the top-level keys, orders and shaping constants; the grid rules are in
//! `grid.rs` and the recipe book in `recipes.rs`.

use std::collections::BTreeMap;

use super::grid::parse_grid;
use super::recipes::{reference_int, resolve_recipes};
use crate::layout::{Layout, LayoutError, Shaping};
use crate::pyliteral::{self, Loc, PyValue, Spanned};
use crate::recipe::{Recipe, MAX_INGREDIENTS};

/// Keys that go to `Recipe.configure` in the reference.
const RECIPE_KEYS: [&str; 9] = [
    "onion_value",
    "tomato_value",
    "onion_time",
    "tomato_time",
    "recipe_values",
    "recipe_times",
    "cook_time",
    "delivery_reward",
    "max_num_ingredients",
];

/// Keys read by the gridworld itself.
const LAYOUT_KEYS: [&str; 7] = [
    "grid",
    "start_all_orders",
    "start_bonus_orders",
    "rew_shaping_params",
    "order_bonus",
    "start_state",
    "old_dynamics",
];

/// The message for an order that old dynamics cannot cook.
pub(crate) fn old_dynamics_message(r: Recipe) -> String {
    format!(
        "old_dynamics needs every order to have exactly 3 ingredients, but order {} has {}",
        recipe_text(r),
        r.len()
    )
}

/// A recipe as the reference prints an order's ingredients: `['onion', 'tomato']`.
pub(super) fn recipe_text(r: Recipe) -> String {
    let names: Vec<&str> = std::iter::repeat_n("'onion'", r.onions as usize)
        .chain(std::iter::repeat_n("'tomato'", r.tomatoes as usize))
        .collect();
    format!("[{}]", names.join(", "))
}

pub(super) struct Ctx<'a> {
    pub(super) origin: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, loc: Loc, message: impl Into<String>) -> LayoutError {
        LayoutError {
            origin: self.origin.to_string(),
            loc: Some(loc),
            message: message.into(),
        }
    }
}

/// A top-level key with where it was written.
pub(super) struct Entry<'a> {
    pub(super) key_loc: Loc,
    pub(super) value: &'a Spanned,
}

impl Layout {
    /// Parses and validates a layout; `origin` (a path or `builtin:NAME`) prefixes every error.
    pub fn parse(origin: &str, name: &str, text: &str) -> Result<Layout, LayoutError> {
        let cx = Ctx { origin };
        let root = pyliteral::parse(text).map_err(|e| cx.err(e.loc, e.message))?;
        let PyValue::Dict(pairs) = &root.value else {
            return Err(cx.err(
                root.loc,
                format!(
                    "expected a dict at the top of the file, found {}",
                    root.value.kind()
                ),
            ));
        };

        let mut warnings = Vec::new();
        let mut entries: BTreeMap<&str, Entry> = BTreeMap::new();
        for (k, v) in pairs {
            let PyValue::Str(key) = &k.value else {
                return Err(cx.err(
                    k.loc,
                    format!("expected a string key, found {}", k.value.kind()),
                ));
            };
            if let Some(prev) = entries.get(key.as_str()) {
                warnings.push(format!(
                    "key '{key}' appears at {} and {}; the last one is used (as Python does)",
                    prev.key_loc, k.loc
                ));
            } else if !LAYOUT_KEYS.contains(&key.as_str()) && !RECIPE_KEYS.contains(&key.as_str()) {
                warnings.push(format!(
                    "unknown key '{key}' at {} is ignored (the reference ignores it too; misspelled?)",
                    k.loc
                ));
            }
            entries.insert(
                key,
                Entry {
                    key_loc: k.loc,
                    value: v,
                },
            );
        }
        let get = |key: &str| entries.get(key).map(|e| e.value);

        let grid = get("grid").ok_or_else(|| cx.err(root.loc, "missing key 'grid'"))?;
        let (width, height, tiles, start_positions) = parse_grid(&cx, grid)?;

        let max_ingredients = match get("max_num_ingredients") {
            None => 3,
            Some(v) => match v.value {
                PyValue::Int(n) if (1..=MAX_INGREDIENTS as i64).contains(&n) => n as usize,
                _ => {
                    return Err(cx.err(
                        v.loc,
                        format!(
                            "max_num_ingredients must be an integer from 1 to {MAX_INGREDIENTS}, found {}",
                            show(v)
                        ),
                    ))
                }
            },
        };

        let all_listed = match get("start_all_orders") {
            None => Vec::new(),
            Some(v) => parse_orders(&cx, v, "start_all_orders", max_ingredients)?,
        };
        let bonus_listed = match get("start_bonus_orders") {
            None => Vec::new(),
            Some(v) => parse_orders(&cx, v, "start_bonus_orders", max_ingredients)?,
        };
        if !all_listed.is_empty() {
            if let Some((r, loc)) = bonus_listed
                .iter()
                .find(|(r, _)| !all_listed.iter().any(|(a, _)| a == r))
            {
                return Err(cx.err(
                    *loc,
                    format!("bonus order {} is not in start_all_orders", recipe_text(*r)),
                ));
            }
        }

        let old_dynamics = match get("old_dynamics") {
            None => false,
            Some(v) => match v.value {
                PyValue::Bool(b) => b,
                _ => {
                    return Err(cx.err(
                        v.loc,
                        format!("old_dynamics must be True or False, found {}", show(v)),
                    ))
                }
            },
        };
        // The reference asserts `all(len(order) == 3 for order in start_all_orders)`, which an empty list
        // ("every recipe") passes; so does this.
        if old_dynamics {
            if let Some((r, loc)) = all_listed.iter().find(|(r, _)| r.len() != 3) {
                return Err(cx.err(*loc, old_dynamics_message(*r)));
            }
        }

        let order_bonus = match get("order_bonus") {
            None => 2.0,
            Some(v) => number(&cx, v, "order_bonus")?,
        };
        let shaping = match get("rew_shaping_params") {
            None => Shaping::default(),
            Some(v) => parse_shaping(&cx, v, &mut warnings)?,
        };
        let start_state = match get("start_state") {
            None => None,
            Some(v) => match v.value {
                PyValue::None => None,
                PyValue::Dict(_) => Some(
                    v.to_json()
                        .map_err(|e| cx.err(e.loc, format!("start_state: {}", e.message)))?,
                ),
                _ => {
                    return Err(cx.err(
                        v.loc,
                        format!(
                            "start_state must be a dict (a to_dict state), found {}",
                            show(v)
                        ),
                    ))
                }
            },
        };

        let orders: Vec<Recipe> = all_listed.iter().map(|(r, _)| *r).collect();
        let recipes = resolve_recipes(&cx, &entries, &orders, max_ingredients)?;

        let mut all_orders = orders;
        all_orders.sort_by_key(|r| reference_int(*r, max_ingredients));
        let mut bonus_orders: Vec<Recipe> = bonus_listed.iter().map(|(r, _)| *r).collect();
        bonus_orders.sort_by_key(|r| reference_int(*r, max_ingredients));

        Ok(Layout {
            name: name.to_string(),
            source: text.to_string(),
            width,
            height,
            tiles,
            start_positions,
            all_orders,
            bonus_orders,
            order_bonus,
            shaping,
            recipes,
            old_dynamics,
            start_state,
            origin: origin.to_string(),
            warnings,
        })
    }
}

/// A value as it might be written, for messages.
pub(super) fn show(v: &Spanned) -> String {
    match &v.value {
        PyValue::None => "None".into(),
        PyValue::Bool(b) => if *b { "True" } else { "False" }.into(),
        PyValue::Int(i) => i.to_string(),
        PyValue::Float(x) => format!("{x:?}"),
        PyValue::Str(s) => format!("{s:?}"),
        other => other.kind().into(),
    }
}

/// A list of `{"ingredients": [...]}` dicts; each recipe with where it was written. Rejects repeats.
fn parse_orders(
    cx: &Ctx,
    v: &Spanned,
    key: &str,
    max: usize,
) -> Result<Vec<(Recipe, Loc)>, LayoutError> {
    let (PyValue::List(items) | PyValue::Tuple(items)) = &v.value else {
        return Err(cx.err(
            v.loc,
            format!(
                "{key} must be a list of {{\"ingredients\": [...]}} dicts, found {}",
                v.value.kind()
            ),
        ));
    };
    let mut out: Vec<(Recipe, Loc)> = Vec::new();
    for item in items {
        let PyValue::Dict(pairs) = &item.value else {
            return Err(cx.err(item.loc, format!("an order in {key} must be a dict like {{\"ingredients\": [\"onion\"]}}, found {}", item.value.kind())));
        };
        for (k, _) in pairs {
            if !matches!(&k.value, PyValue::Str(s) if s == "ingredients") {
                return Err(cx.err(
                    k.loc,
                    format!(
                        "unexpected key {} in an order of {key}: an order has only \"ingredients\"",
                        show(k)
                    ),
                ));
            }
        }
        let Some(ings) = item.get("ingredients") else {
            return Err(cx.err(
                item.loc,
                format!("an order in {key} is missing \"ingredients\""),
            ));
        };
        let (PyValue::List(list) | PyValue::Tuple(list)) = &ings.value else {
            return Err(cx.err(
                ings.loc,
                format!(
                    "ingredients must be a list of \"onion\"/\"tomato\", found {}",
                    ings.value.kind()
                ),
            ));
        };
        let (mut onions, mut tomatoes) = (0usize, 0usize);
        for ing in list {
            match &ing.value {
                PyValue::Str(s) if s == "onion" => onions += 1,
                PyValue::Str(s) if s == "tomato" => tomatoes += 1,
                _ => {
                    return Err(cx.err(
                        ing.loc,
                        format!(
                            "unknown ingredient {}: expected \"onion\" or \"tomato\"",
                            show(ing)
                        ),
                    ))
                }
            }
        }
        let n = onions + tomatoes;
        if n == 0 {
            return Err(cx.err(ings.loc, format!("an order in {key} has no ingredients")));
        }
        if n > max {
            return Err(cx.err(
                ings.loc,
                format!("an order in {key} has {n} ingredients; max_num_ingredients is {max}"),
            ));
        }
        let r = Recipe::new(onions as u8, tomatoes as u8);
        if let Some((_, first)) = out.iter().find(|(o, _)| *o == r) {
            return Err(cx.err(
                item.loc,
                format!(
                    "order {} appears twice in {key} (first at {first})",
                    recipe_text(r)
                ),
            ));
        }
        out.push((r, item.loc));
    }
    Ok(out)
}

/// An int or float that is not NaN (infinity allowed).
pub(super) fn number(cx: &Ctx, v: &Spanned, what: &str) -> Result<f64, LayoutError> {
    match v.value {
        PyValue::Int(i) => Ok(i as f64),
        PyValue::Float(x) if !x.is_nan() => Ok(x),
        _ => Err(cx.err(v.loc, format!("{what} must be a number, found {}", show(v)))),
    }
}

fn parse_shaping(
    cx: &Ctx,
    v: &Spanned,
    warnings: &mut Vec<String>,
) -> Result<Shaping, LayoutError> {
    let PyValue::Dict(pairs) = &v.value else {
        if v.value == PyValue::None {
            return Ok(Shaping::default());
        }
        return Err(cx.err(
            v.loc,
            format!(
                "rew_shaping_params must be None or a dict, found {}",
                v.value.kind()
            ),
        ));
    };
    const KEYS: [&str; 6] = [
        "PLACEMENT_IN_POT_REW",
        "DISH_PICKUP_REWARD",
        "SOUP_PICKUP_REWARD",
        "DISH_DISP_DISTANCE_REW",
        "POT_DISTANCE_REW",
        "SOUP_DISTANCE_REW",
    ];
    for (k, _) in pairs {
        match &k.value {
            PyValue::Str(s) if KEYS.contains(&s.as_str()) => {}
            _ => warnings.push(format!(
                "unknown key {} in rew_shaping_params at {} is ignored",
                show(k),
                k.loc
            )),
        }
    }
    let mut vals = [0.0; 6];
    for (slot, key) in vals.iter_mut().zip(KEYS) {
        let Some(x) = v.get(key) else {
            return Err(cx.err(
                v.loc,
                format!(
                    "rew_shaping_params is missing \"{key}\" (it needs all of {})",
                    KEYS.join(", ")
                ),
            ));
        };
        *slot = number(cx, x, key)?;
    }
    Ok(Shaping {
        placement_in_pot: vals[0],
        dish_pickup: vals[1],
        soup_pickup: vals[2],
        dish_disp_distance: vals[3],
        pot_distance: vals[4],
        soup_distance: vals[5],
    })
}
