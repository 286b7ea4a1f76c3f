//! INTERACT: what a player does to the tile it faces, and the events and shaped rewards that go with it
//! (kitchen-rules.md 1.3 and 1.8).
//!
//! Players resolve in index order and each sees the changes made by the ones before it. The pot counts
//! that the "useful" predicates read are taken once before any interact ([`PotSummary`]), while
//! everything else (held items, dishes on counters) is read live, exactly as the reference does.
//! Pickups and drops are logged before they happen, which is why a dish picked up from a counter is
//! never a useful dish pickup (the dish is still on the counter when it is judged).

use crate::events::Event;
use crate::geom::Pos;
use crate::kitchen::{Kitchen, PotStatus, StepInfo};
use crate::recipe::Ingredient;
use crate::state::{Item, Object, Soup, State};
use crate::tile::Tile;

/// Pot counts from the state before any interact of the step (the reference's `pot_states`).
pub(crate) struct PotSummary {
    /// Cooking + ready + idle with the maximum number of ingredients.
    full: usize,
    /// Ready + cooking + partially full (1 to max-1 idle ingredients): what a dish could serve.
    /// An idle pot at the maximum is not counted (a reference quirk).
    dish_targets: usize,
}

impl Kitchen {
    /// Counts the pots the "useful" predicates need.
    pub(crate) fn pot_summary(&self, state: &State) -> PotSummary {
        let max = self.max_ingredients() as u8;
        let mut sum = PotSummary {
            full: 0,
            dish_targets: 0,
        };
        for &pot in self.positions(Tile::Pot) {
            match self.pot_status(state, pot) {
                PotStatus::Empty => {}
                PotStatus::Idle(n) if n == max => sum.full += 1,
                PotStatus::Idle(n) => {
                    if n >= 1 {
                        sum.dish_targets += 1;
                    }
                }
                PotStatus::Cooking | PotStatus::Ready => {
                    sum.full += 1;
                    sum.dish_targets += 1;
                }
            }
        }
        sum
    }

    /// Resolves player `i`'s interact on the tile it faces.
    pub(crate) fn interact(&self, s: &mut State, i: usize, pots: &PotSummary, info: &mut StepInfo) {
        let p = s.players[i];
        let target = p.pos.step(p.facing);
        match (self.tile(target), p.held) {
            (Tile::Counter, held) => {
                let at = s.objects.iter().position(|o| o.pos == target);
                match (held, at) {
                    (Some(item), None) => {
                        self.log_drop(s, i, &item, pots, info);
                        s.players[i].held = None;
                        s.objects.push(Object { pos: target, item });
                    }
                    (None, Some(k)) => {
                        let item = s.objects[k].item;
                        self.log_pickup(s, i, &item, pots, info);
                        s.objects.remove(k);
                        s.players[i].held = Some(item);
                    }
                    _ => {}
                }
            }
            (Tile::OnionDispenser, None) => {
                self.log_pickup(s, i, &Item::Onion, pots, info);
                s.players[i].held = Some(Item::Onion);
            }
            // The reference logs nothing for the tomato dispenser.
            (Tile::TomatoDispenser, None) => s.players[i].held = Some(Item::Tomato),
            (Tile::DishDispenser, None) => {
                self.log_pickup(s, i, &Item::Dish, pots, info);
                if self.is_dish_pickup_useful(s, pots) {
                    info.shaped[i] += self.layout().shaping.dish_pickup;
                }
                s.players[i].held = Some(Item::Dish);
            }
            // Only the new dynamics start cooking on an interact.
            (Tile::Pot, None) if !self.layout().old_dynamics => {
                if let Some(soup) = soup_at_mut(s, target) {
                    if soup.is_idle() && soup.len > 0 {
                        soup.cooking_tick = 0;
                    }
                }
            }
            (Tile::Pot, Some(Item::Dish)) => {
                let at = s.objects.iter().position(|o| o.pos == target);
                if let Some(k) = at {
                    if let Item::Soup(soup) = s.objects[k].item {
                        if self.is_ready(&soup) {
                            info.events[i].insert(Event::SoupPickup);
                            s.objects.remove(k);
                            s.players[i].held = Some(Item::Soup(soup));
                            info.shaped[i] += self.layout().shaping.soup_pickup;
                        }
                    }
                }
            }
            (Tile::Pot, Some(held @ (Item::Onion | Item::Tomato))) => {
                self.pot_ingredient(s, i, target, held, info);
            }
            (Tile::Serving, Some(Item::Soup(soup))) => {
                // The reference asserts the soup is ready; only ready soups ever leave a pot, and a
                // hand-made state holding an unfinished soup is served the same way.
                let value = self.recipe_value(s, soup.recipe());
                info.sparse[i] += value;
                s.players[i].held = None;
                info.events[i].insert(Event::SoupDelivery);
            }
            _ => {}
        }
    }

    /// Puts the held ingredient into the pot at `target` unless it is full; creates the soup if the
    /// pot was empty (an empty soup stays even then, as in the reference).
    fn pot_ingredient(
        &self,
        s: &mut State,
        i: usize,
        target: Pos,
        held: Item,
        info: &mut StepInfo,
    ) {
        let ing = if held == Item::Onion {
            Ingredient::Onion
        } else {
            Ingredient::Tomato
        };
        if s.object_at(target).is_none() {
            s.objects.push(Object {
                pos: target,
                item: Item::Soup(Soup::empty()),
            });
        }
        let max = self.max_ingredients();
        let Some(soup) = soup_at_mut(s, target) else {
            return;
        };
        if !soup.is_idle() || soup.len as usize >= max {
            return;
        }
        let before = soup.recipe();
        soup.ingredients[soup.len as usize] = ing;
        soup.len += 1;
        let after = soup.recipe();
        s.players[i].held = None;
        info.shaped[i] += self.layout().shaping.placement_in_pot;

        let old_val = self.best_reachable_value(s, before.onions, before.tomatoes);
        let new_val = self.best_reachable_value(s, after.onions, after.tomatoes);
        let ev = &mut info.events[i];
        let onion = ing == Ingredient::Onion;
        let pick = |o: Event, t: Event| if onion { o } else { t };
        ev.insert(pick(Event::PottingOnion, Event::PottingTomato));
        if old_val == new_val {
            ev.insert(pick(
                Event::OptimalOnionPotting,
                Event::OptimalTomatoPotting,
            ));
        }
        if new_val > 0.0 {
            ev.insert(pick(Event::ViableOnionPotting, Event::ViableTomatoPotting));
        }
        if old_val > 0.0 && new_val == 0.0 {
            ev.insert(pick(
                Event::CatastrophicOnionPotting,
                Event::CatastrophicTomatoPotting,
            ));
        }
        if old_val == 0.0 {
            ev.insert(pick(
                Event::UselessOnionPotting,
                Event::UselessTomatoPotting,
            ));
        }
    }

    /// `log_object_pickup`: the pickup event and, for ingredients and dishes, whether it was useful.
    fn log_pickup(&self, s: &State, i: usize, item: &Item, pots: &PotSummary, info: &mut StepInfo) {
        let ev = &mut info.events[i];
        match item {
            Item::Onion | Item::Tomato => {
                let onion = *item == Item::Onion;
                ev.insert(if onion {
                    Event::OnionPickup
                } else {
                    Event::TomatoPickup
                });
                if self.is_ingredient_pickup_useful(s, i, pots) {
                    ev.insert(if onion {
                        Event::UsefulOnionPickup
                    } else {
                        Event::UsefulTomatoPickup
                    });
                }
            }
            Item::Dish => {
                ev.insert(Event::DishPickup);
                if self.is_dish_pickup_useful(s, pots) {
                    ev.insert(Event::UsefulDishPickup);
                }
            }
            Item::Soup(_) => ev.insert(Event::SoupPickup),
        }
    }

    /// `log_object_drop`: the drop event and, for ingredients and dishes, whether it was useful.
    fn log_drop(&self, s: &State, i: usize, item: &Item, pots: &PotSummary, info: &mut StepInfo) {
        let two = self.num_players() == 2;
        let ev = &mut info.events[i];
        match item {
            Item::Onion | Item::Tomato => {
                let onion = *item == Item::Onion;
                ev.insert(if onion {
                    Event::OnionDrop
                } else {
                    Event::TomatoDrop
                });
                let all_full = pots.full == self.positions(Tile::Pot).len();
                if two && all_full && !other_holds(s, i, Item::Dish) {
                    ev.insert(if onion {
                        Event::UsefulOnionDrop
                    } else {
                        Event::UsefulTomatoDrop
                    });
                }
            }
            Item::Dish => {
                ev.insert(Event::DishDrop);
                if two && pots.full == 0 && !other_holds(s, i, Item::Onion) {
                    ev.insert(Event::UsefulDishDrop);
                }
            }
            Item::Soup(_) => ev.insert(Event::SoupDrop),
        }
    }

    /// Always useful unless every pot is full and the other player has no dish (2 players only).
    fn is_ingredient_pickup_useful(&self, s: &State, i: usize, pots: &PotSummary) -> bool {
        if self.num_players() != 2 {
            return false;
        }
        let all_full = pots.full == self.positions(Tile::Pot).len();
        !all_full || other_holds(s, i, Item::Dish)
    }

    /// No dish on any counter and fewer dishes in hand than pots a dish could serve (2 players only).
    fn is_dish_pickup_useful(&self, s: &State, pots: &PotSummary) -> bool {
        if self.num_players() != 2 {
            return false;
        }
        // Objects lie only on counters and pots, and pots hold only soups.
        let dish_on_counter = s.objects.iter().any(|o| o.item == Item::Dish);
        let dishes_held = s
            .players
            .iter()
            .filter(|p| p.held == Some(Item::Dish))
            .count();
        !dish_on_counter && dishes_held < pots.dish_targets
    }
}

/// Whether the other player of a pair (`players[1 - i]`) holds `item` (compared by kind). Only
/// asked with two players; a hand-built state with another count reads as "no".
fn other_holds(s: &State, i: usize, item: Item) -> bool {
    let other = if i < 2 { s.players.get(1 - i) } else { None };
    other.is_some_and(|p| p.held == Some(item))
}

/// The soup lying at `pos`, if there is one.
fn soup_at_mut(s: &mut State, pos: Pos) -> Option<&mut Soup> {
    s.objects
        .iter_mut()
        .find(|o| o.pos == pos)
        .and_then(|o| match &mut o.item {
            Item::Soup(soup) => Some(soup),
            _ => None,
        })
}
