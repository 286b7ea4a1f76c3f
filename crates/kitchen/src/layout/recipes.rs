//! A layout's recipe book: the reference's `Recipe.configure` and `Recipe.value`/`Recipe.time`, resolved per
//! layout (kitchen-rules.md 1.7) instead of in one process-wide class.

use std::collections::BTreeMap;

use super::parse::{number, recipe_text, show, Ctx, Entry};
use crate::layout::{LayoutError, RecipeBook};
use crate::pyliteral::{Loc, PyValue, Spanned};
use crate::recipe::{Recipe, MAX_INGREDIENTS};

/// The reference's default value and cook time of any recipe.
const DEFAULT_RECIPE_VALUE: f64 = 20.0;
const DEFAULT_RECIPE_TIME: u32 = 20;

/// The reference's `int(recipe)`, whose base depends on `max_num_ingredients`; with the default 3 it
/// orders recipes exactly as `Recipe`'s `Ord` does, and for other maxima it keeps orders in the
/// reference's order.
pub(super) fn reference_int(r: Recipe, max: usize) -> u64 {
    let base = max as u64 + 1;
    let enc = r.onions as u64 + base * r.tomatoes as u64;
    let mixed = r.onions > 0 && r.tomatoes > 0;
    enc + if mixed { enc * base * base } else { 0 }
}

/// A recipe value setting: a number, or None (present but falsy, as in the reference).
fn opt_value(cx: &Ctx, v: &Spanned, key: &str) -> Result<Option<f64>, LayoutError> {
    match v.value {
        PyValue::None => Ok(None),
        _ => number(cx, v, key).map(Some),
    }
}

/// A cook time: a non-negative integer, or None.
fn opt_time(cx: &Ctx, v: &Spanned, key: &str) -> Result<Option<u32>, LayoutError> {
    match v.value {
        PyValue::None => Ok(None),
        PyValue::Int(i) if (0..=u32::MAX as i64).contains(&i) => Ok(Some(i as u32)),
        _ => Err(cx.err(
            v.loc,
            format!(
                "{key} must be a non-negative integer number of ticks, found {}",
                show(v)
            ),
        )),
    }
}

fn list_items<'a>(cx: &Ctx, v: &'a Spanned, key: &str) -> Result<&'a [Spanned], LayoutError> {
    match &v.value {
        PyValue::List(items) | PyValue::Tuple(items) => Ok(items),
        _ => Err(cx.err(
            v.loc,
            format!("{key} must be a list, found {}", v.value.kind()),
        )),
    }
}

/// `Recipe.configure` resolved for this layout: the same checks (by presence, in the same order) and the same
/// precedence and truthiness rules (a zero or None setting falls through to the next rule).
pub(super) fn resolve_recipes(
    cx: &Ctx,
    entries: &BTreeMap<&str, Entry>,
    orders: &[Recipe],
    max: usize,
) -> Result<RecipeBook, LayoutError> {
    let has = |k: &str| entries.contains_key(k);
    let at = |k: &str| {
        entries
            .get(k)
            .map(|e| e.key_loc)
            .unwrap_or(Loc { line: 1, col: 1 })
    };
    // Both ingredients' settings or neither (times first, then values), then no two ways of
    // giving the values, then the same for the times: `Recipe.configure`'s checks in its order.
    for kind in ["time", "value"] {
        let (onion, tomato) = (format!("onion_{kind}"), format!("tomato_{kind}"));
        if has(&tomato) != has(&onion) {
            let key = if has(&tomato) { &tomato } else { &onion };
            return Err(cx.err(
                at(key),
                format!("must specify both '{onion}' and '{tomato}'"),
            ));
        }
    }
    for (kind, single, list) in [
        ("value", "delivery_reward", "recipe_values"),
        ("time", "cook_time", "recipe_times"),
    ] {
        let per_ingredient = has(&format!("tomato_{kind}"));
        let rules = [
            (
                per_ingredient && has(single),
                single,
                format!("<ingredient>_{kind}"),
            ),
            (
                per_ingredient && has(list),
                list,
                format!("<ingredient>_{kind}"),
            ),
            (has(list) && has(single), single, list.to_string()),
        ];
        if let Some((_, key, other)) = rules.iter().find(|(bad, _, _)| *bad) {
            return Err(cx.err(at(key), format!("'{key}' is incompatible with '{other}'")));
        }
    }
    let get = |k: &str| entries.get(k).map(|e| e.value);

    let mut value_map: Vec<(Recipe, f64)> = Vec::new();
    if let Some(v) = get("recipe_values") {
        let items = list_items(cx, v, "recipe_values")?;
        check_paired(cx, v, "recipe_values", items.len(), orders.len())?;
        for (r, x) in orders.iter().zip(items) {
            value_map.push((*r, number(cx, x, "a recipe value")?));
        }
    }
    let mut time_map: Vec<(Recipe, u32)> = Vec::new();
    if let Some(v) = get("recipe_times") {
        let items = list_items(cx, v, "recipe_times")?;
        check_paired(cx, v, "recipe_times", items.len(), orders.len())?;
        for (r, x) in orders.iter().zip(items) {
            let t = opt_time(cx, x, "a recipe time")?.ok_or_else(|| {
                cx.err(
                    x.loc,
                    "a recipe time must be a non-negative integer, found None",
                )
            })?;
            time_map.push((*r, t));
        }
    }
    let val = |k: &str| {
        get(k)
            .map(|v| opt_value(cx, v, k))
            .transpose()
            .map(Option::flatten)
    };
    let tim = |k: &str| {
        get(k)
            .map(|v| opt_time(cx, v, k))
            .transpose()
            .map(Option::flatten)
    };
    // Truthiness: the reference tests `if self._delivery_reward:` etc., so 0 means "not set".
    let truthy_f = |x: Option<f64>| x.filter(|v| *v != 0.0);
    let truthy_t = |x: Option<u32>| x.filter(|v| *v != 0);
    let delivery = truthy_f(val("delivery_reward")?);
    let finite = |k: &str| -> Result<Option<f64>, LayoutError> {
        match val(k)? {
            Some(x) if !x.is_finite() => Err(cx.err(
                get(k).map(|v| v.loc).unwrap_or(Loc { line: 1, col: 1 }),
                format!("{k} must be finite (the reference would compute inf * 0 = nan for recipes without {}s), found {x}", &k[..k.len() - 6]),
            )),
            x => Ok(x),
        }
    };
    let onion_value = truthy_f(finite("onion_value")?);
    let tomato_value = truthy_f(finite("tomato_value")?);
    let cook_time = truthy_t(tim("cook_time")?);
    let onion_time = truthy_t(tim("onion_time")?);
    let tomato_time = truthy_t(tim("tomato_time")?);

    let mut book = RecipeBook {
        max_ingredients: max,
        values: [[0.0; MAX_INGREDIENTS + 1]; MAX_INGREDIENTS + 1],
        times: [[0; MAX_INGREDIENTS + 1]; MAX_INGREDIENTS + 1],
    };
    for r in book.all_recipes() {
        let (o, t) = (r.onions as usize, r.tomatoes as usize);
        // A later duplicate would win in the reference's dict, but orders never repeat (checked earlier).
        let mapped_value = value_map.iter().find(|(m, _)| *m == r).map(|(_, x)| *x);
        let value = if let Some(d) = delivery {
            d
        } else if let Some(x) = mapped_value {
            x
        } else if let (Some(ov), Some(tv)) = (onion_value, tomato_value) {
            ov * o as f64 + tv * t as f64
        } else {
            DEFAULT_RECIPE_VALUE
        };
        let mapped_time = time_map.iter().find(|(m, _)| *m == r).map(|(_, x)| *x);
        let time = if let Some(c) = cook_time {
            c
        } else if let Some(x) = mapped_time {
            x
        } else if let (Some(ot), Some(tt)) = (onion_time, tomato_time) {
            (ot as u64 * o as u64 + tt as u64 * t as u64)
                .try_into()
                .map_err(|_| {
                    cx.err(
                        at("onion_time"),
                        format!("cook time of {} overflows", recipe_text(r)),
                    )
                })?
        } else {
            DEFAULT_RECIPE_TIME
        };
        book.values[o][t] = value;
        book.times[o][t] = time;
    }
    Ok(book)
}

fn check_paired(
    cx: &Ctx,
    v: &Spanned,
    key: &str,
    n: usize,
    orders: usize,
) -> Result<(), LayoutError> {
    if orders == 0 {
        return Err(cx.err(
            v.loc,
            format!("{key} needs a non-empty start_all_orders to pair its entries with"),
        ));
    }
    if n != orders {
        return Err(cx.err(
            v.loc,
            format!(
                "{key} has {n} entries but start_all_orders has {orders}; they are paired in order"
            ),
        ));
    }
    Ok(())
}
