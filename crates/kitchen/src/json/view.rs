//! The `to_dict()` form of a state written straight to a serializer, with no `serde_json::Value`
//! built first: what a server sends and logs every tick.
//!
//! It writes the same bytes as serializing [`Kitchen::state_to_json`] (the same keys in the same
//! order, the same numbers), which stays the one reading of the reference's form; the kitchen's
//! property test checks the two agree on every step of random play.

use serde::ser::{Serialize, SerializeMap, SerializeSeq, Serializer};

use crate::geom::Pos;
use crate::kitchen::Kitchen;
use crate::recipe::Recipe;
use crate::state::{Item, Soup, State};

/// A state as [`Kitchen::state_to_json`] writes it, serialized without an intermediate value.
#[derive(Clone, Copy)]
pub struct StateView<'a> {
    kitchen: &'a Kitchen,
    state: &'a State,
}

impl Kitchen {
    /// `state` in the reference's `to_dict()` form, to serialize directly (see [`StateView`]).
    pub fn state_view<'a>(&'a self, state: &'a State) -> StateView<'a> {
        StateView {
            kitchen: self,
            state,
        }
    }
}

/// `[x, y]`.
struct At(Pos);

impl Serialize for At {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        [self.0.x, self.0.y].serialize(s)
    }
}

/// An object (loose or held) at a position.
struct ItemAt<'a> {
    kitchen: &'a Kitchen,
    item: &'a Item,
    pos: Pos,
}

impl Serialize for ItemAt<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.item {
            Item::Soup(soup) => SoupAt {
                kitchen: self.kitchen,
                soup,
                pos: self.pos,
            }
            .serialize(s),
            other => named(s, other.name(), self.pos),
        }
    }
}

/// `{"name": name, "position": [x, y]}`.
fn named<S: Serializer>(s: S, name: &str, pos: Pos) -> Result<S::Ok, S::Error> {
    let mut m = s.serialize_map(Some(2))?;
    m.serialize_entry("name", name)?;
    m.serialize_entry("position", &At(pos))?;
    m.end()
}

/// A soup's ingredients, each written at the soup's position.
struct Ingredients<'a>(&'a Soup, Pos);

impl Serialize for Ingredients<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let list = self.0.ingredients();
        let mut seq = s.serialize_seq(Some(list.len()))?;
        for i in list {
            seq.serialize_element(&Named(i.name(), self.1))?;
        }
        seq.end()
    }
}

/// A name at a position, as a list element.
struct Named(&'static str, Pos);

impl Serialize for Named {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        named(s, self.0, self.1)
    }
}

/// A soup at a position ([`Kitchen::soup_to_json`]'s keys and order).
struct SoupAt<'a> {
    kitchen: &'a Kitchen,
    soup: &'a Soup,
    pos: Pos,
}

impl Serialize for SoupAt<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (soup, k) = (self.soup, self.kitchen);
        let idle = soup.is_idle();
        let ready = k.is_ready(soup);
        let mut m = s.serialize_map(Some(9))?;
        m.serialize_entry("name", "soup")?;
        m.serialize_entry("position", &At(self.pos))?;
        m.serialize_entry("_ingredients", &Ingredients(soup, self.pos))?;
        m.serialize_entry("cooking_tick", &soup.cooking_tick)?;
        m.serialize_entry("is_cooking", &(!idle && !ready))?;
        m.serialize_entry("is_ready", &ready)?;
        m.serialize_entry("is_idle", &idle)?;
        let cook_time = if idle { -1 } else { k.cook_time(soup) as i64 };
        m.serialize_entry("cook_time", &cook_time)?;
        m.serialize_entry("_cooking_tick", &soup.cooking_tick)?;
        m.end()
    }
}

/// The players, each `{"position", "orientation", "held_object"}`.
struct Players<'a>(StateView<'a>);

impl Serialize for Players<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let players = &self.0.state.players;
        let mut seq = s.serialize_seq(Some(players.len()))?;
        for p in players {
            seq.serialize_element(&PlayerView(self.0.kitchen, p))?;
        }
        seq.end()
    }
}

struct PlayerView<'a>(&'a Kitchen, &'a crate::state::Player);

impl Serialize for PlayerView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let p = self.1;
        let (dx, dy) = p.facing.vector();
        let mut m = s.serialize_map(Some(3))?;
        m.serialize_entry("position", &At(p.pos))?;
        m.serialize_entry("orientation", &[dx, dy])?;
        let held = p.held.as_ref().map(|item| ItemAt {
            kitchen: self.0,
            item,
            pos: p.pos,
        });
        m.serialize_entry("held_object", &held)?;
        m.end()
    }
}

/// The loose objects.
struct Objects<'a>(StateView<'a>);

impl Serialize for Objects<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let objects = &self.0.state.objects;
        let mut seq = s.serialize_seq(Some(objects.len()))?;
        for o in objects {
            seq.serialize_element(&ItemAt {
                kitchen: self.0.kitchen,
                item: &o.item,
                pos: o.pos,
            })?;
        }
        seq.end()
    }
}

/// Orders as `{"ingredients": [names]}`, sorted as [`Kitchen::state_to_json`] sorts them.
struct Orders<'a>(&'a [Recipe]);

impl Serialize for Orders<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // Orders are usually kept sorted already; otherwise a small sorted copy, as the value
        // writer makes.
        let copy;
        let sorted = if self.0.is_sorted() {
            self.0
        } else {
            let mut v = self.0.to_vec();
            v.sort();
            copy = v;
            &copy
        };
        let mut seq = s.serialize_seq(Some(sorted.len()))?;
        for &r in sorted {
            seq.serialize_element(&OrderView(r))?;
        }
        seq.end()
    }
}

struct OrderView(Recipe);

impl Serialize for OrderView {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        struct Names(Recipe);
        impl Serialize for Names {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let r = self.0;
                let mut seq = s.serialize_seq(Some(r.len()))?;
                for _ in 0..r.onions {
                    seq.serialize_element("onion")?;
                }
                for _ in 0..r.tomatoes {
                    seq.serialize_element("tomato")?;
                }
                seq.end()
            }
        }
        let mut m = s.serialize_map(Some(1))?;
        m.serialize_entry("ingredients", &Names(self.0))?;
        m.end()
    }
}

impl Serialize for StateView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let state = self.state;
        let all: &[Recipe] = if state.all_orders.is_empty() {
            self.kitchen.all_recipes()
        } else {
            &state.all_orders
        };
        let mut m = s.serialize_map(Some(5))?;
        m.serialize_entry("players", &Players(*self))?;
        m.serialize_entry("objects", &Objects(*self))?;
        m.serialize_entry("bonus_orders", &Orders(&state.bonus_orders))?;
        m.serialize_entry("all_orders", &Orders(all))?;
        m.serialize_entry("timestep", &state.timestep)?;
        m.end()
    }
}
