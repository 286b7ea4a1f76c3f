//! The task bots' choice of what to do next, from the current state and the role.

use super::facts::{Facts, PotFact};
use super::{Intent, Phase, TaskBot, TaskRole};
use crate::planner::NodeId;
use kitchen::{Item, Kitchen, Pos, PotStatus, State};

/// Steps an item staged for the partner may lie untouched before we stop staging for it.
const IGNORED_AFTER: u32 = 12;

/// Steps an ingredient we put down to free our hands is not picked up again for future soups.
const SET_DOWN_MEMORY: u32 = 20;

/// Steps a goal cell we got stuck behind is avoided while someone still stands on it.
const AVOID_FOR: u32 = 20;

impl TaskBot {
    /// Chooses this step's intent.
    pub(super) fn decide(&mut self, kitchen: &Kitchen, state: &State, me: usize) -> Intent {
        self.me.set(me);
        // Stuck behind someone: avoid goal cells they stand on for a while, or we would keep
        // choosing them again as soon as we move.
        let now = state.timestep;
        self.avoid.retain(|(_, until)| now < *until);
        if self.nav.stuck > 0 {
            for (i, o) in state.players.iter().enumerate() {
                if i != me && !self.avoid.iter().any(|(p, _)| *p == o.pos) {
                    self.avoid.push((o.pos, now + AVOID_FOR));
                }
            }
        }
        let f = self.facts(kitchen, state, me);
        self.track_handed(state);
        let intent = match state.players[me].held {
            Some(Item::Soup(_)) => self.with_soup(state, &f),
            Some(Item::Dish) => self.with_dish(state, &f),
            Some(_) => self.with_ingredient(state, &f),
            None => self.empty_handed(state, &f),
        };
        self.last_feature.set(match intent {
            Intent::Use { feature, .. } | Intent::Wait(feature) => Some(feature),
            Intent::Idle => None,
        });
        intent
    }

    /// Remembers that we are putting the held item down on `counter` this step (if we are there).
    fn note_set_down(&mut self, state: &State, f: &Facts, counter: Pos) {
        if let Some(g) = self.best_goal(state, f.me, counter) {
            if g == f.node {
                self.set_down.retain(|(c, _)| *c != counter);
                self.set_down.push((counter, state.timestep));
            }
        }
    }

    /// Notices items we staged for the partner that it left lying.
    fn track_handed(&mut self, state: &State) {
        let now = state.timestep;
        self.handed.retain(|(c, _)| state.object_at(*c).is_some());
        if self
            .handed
            .iter()
            .any(|(_, t)| now.saturating_sub(*t) > IGNORED_AFTER)
        {
            self.partner_ignores_staging = true;
            self.handed.clear();
        }
    }

    fn with_soup(&mut self, state: &State, f: &Facts) -> Intent {
        let serving = self.map.f.serving.clone();
        if let Some(i) = self.use_best(
            state,
            f,
            serving
                .iter()
                .copied()
                .filter(|s| self.map.reachable(*s, f.comp)),
        ) {
            return i;
        }
        let toward = serving.iter().fold(0, |m, s| m | self.map.comps_of(*s));
        self.use_best(state, f, self.pass_counters(state, f, toward))
            .unwrap_or(Intent::Idle)
    }

    fn with_dish(&mut self, state: &State, f: &Facts) -> Intent {
        let pick = |pred: &dyn Fn(&PotFact) -> bool| {
            self.use_best(
                state,
                f,
                f.pots.iter().filter(|p| p.reach && pred(p)).map(|p| p.pos),
            )
        };
        if let Some(i) = pick(&|p| p.status == PotStatus::Ready) {
            return i;
        }
        if let Some(i) = pick(&|p| p.status == PotStatus::Cooking) {
            return i;
        }
        if !f.reaches_pot {
            let toward = self.pot_comps(f, |_| true);
            let passed = self.counters_with(state, f, |i| *i == Item::Dish).count() as u32;
            let wanted = f.pending + f.nearly_full;
            if passed < wanted.max(1) {
                if let Some(i) = self.use_best(state, f, self.pass_counters(state, f, toward)) {
                    return i;
                }
            }
            return Intent::Idle;
        }
        // Nothing cooking: a full-task expert puts the dish down if the pots need ingredients that
        // nobody is bringing, and goes to fetch them.
        if self.role == TaskRole::All
            && f.pending == 0
            && f.need_now > f.others_ing + f.counter_ing_mine
        {
            if let Some(i) = self.use_best(state, f, self.empty_counters(state, f)) {
                return i;
            }
        }
        let waiting = f
            .pots
            .iter()
            .filter(|p| p.reach)
            .max_by_key(|p| match p.status {
                PotStatus::Idle(n) => n as i32,
                _ => -1,
            })
            .map(|p| p.pos);
        waiting.map_or(Intent::Idle, Intent::Wait)
    }

    fn with_ingredient(&mut self, state: &State, f: &Facts) -> Intent {
        let needy: Vec<&PotFact> = f
            .pots
            .iter()
            .filter(|p| p.reach && matches!(p.status, PotStatus::Empty | PotStatus::Idle(0..=2)))
            .filter(|p| !self.blocked(state, f.me, p.pos))
            .collect();
        if self.stocking(f) {
            if let Some(i) = self.stage_one(state) {
                return i;
            }
            self.phase = Phase::Feed;
        }
        if !needy.is_empty() {
            if let Some(i) = self.hand_over_ingredient(state, f) {
                return i;
            }
            // Prefer the fullest pot: each ingredient already in counts as two steps.
            let start = f.node;
            let best = needy
                .iter()
                .filter_map(|p| {
                    let (_, c) = self.goal_cost(state, f.me, start, p.pos)?;
                    let n = match p.status {
                        PotStatus::Idle(n) => n as u32,
                        _ => 0,
                    };
                    Some((c + 6 - 2 * n, p.pos))
                })
                .min_by_key(|(c, _)| *c);
            if let Some((_, pos)) = best {
                return Intent::Use {
                    feature: pos,
                    at: None,
                };
            }
        }
        if !f.reaches_pot {
            let toward = self.pot_comps(f, |_| true);
            if let Some(i) = self.use_best(state, f, self.pass_counters(state, f, toward)) {
                return i;
            }
            return Intent::Idle;
        }
        // Every reachable pot is full or cooking: a full-task expert frees its hands if a dish is
        // wanted now or a full pot waits to be started.
        if self.role == TaskRole::All {
            let dish_wanted = self.dish_errand(state, f).is_some();
            let uncooked = f
                .pots
                .iter()
                .any(|p| p.reach && p.status == PotStatus::Idle(3));
            if dish_wanted || uncooked {
                if let Some(i) = self.use_best(state, f, self.empty_counters(state, f)) {
                    if let Intent::Use { feature, .. } = i {
                        self.note_set_down(state, f, feature);
                    }
                    return i;
                }
            }
        }
        let near = f
            .pots
            .iter()
            .filter(|p| p.reach)
            .min_by_key(|p| p.remaining)
            .map(|p| p.pos);
        near.map_or(Intent::Idle, Intent::Wait)
    }

    /// Whether the ingredients expert is in the stocking phase of stage-then-feed.
    fn stocking(&self, f: &Facts) -> bool {
        self.expert
            && self.role == TaskRole::Ingredients
            && !self.map.stage.is_empty()
            && self.phase == Phase::Stock
            && f.reaches_pot
    }

    /// Ingredients lying on the stage counters.
    fn staged(&self, state: &State) -> u32 {
        self.map
            .stage
            .iter()
            .filter(|s| {
                state
                    .object_at(s.counter)
                    .is_some_and(|o| matches!(o.item, Item::Onion | Item::Tomato))
            })
            .count() as u32
    }

    /// Puts the held ingredient on a free stage counter from the dispenser side, if more are wanted.
    fn stage_one(&self, state: &State) -> Option<Intent> {
        let target = self.stage_target(state);
        if self.staged(state) >= target {
            return None;
        }
        self.map
            .stage
            .iter()
            .find(|s| state.object_at(s.counter).is_none())
            .map(|s| Intent::Use {
                feature: s.counter,
                at: Some(s.place_from),
            })
    }

    /// How many ingredients the stocking phase aims for: every stage counter.
    fn stage_target(&self, _state: &State) -> u32 {
        self.map.stage.len() as u32
    }

    /// The full-task expert hands an ingredient over a counter when an idle partner on the other
    /// side would get it into a pot sooner than we would.
    fn hand_over_ingredient(&mut self, state: &State, f: &Facts) -> Option<Intent> {
        if self.role != TaskRole::All || self.partner_ignores_staging || state.players.len() != 2 {
            return None;
        }
        let other = 1 - f.me;
        if state.players[other].held.is_some() {
            return None;
        }
        let pl = &self.map.planner;
        let pots: Vec<Pos> = f.pots.iter().filter(|p| p.reach).map(|p| p.pos).collect();
        let direct = self.map.cost_to_any(f.node, &pots)?;
        let op = &state.players[other];
        let onode = pl.node(op.pos, op.facing)?;
        let mut best: Option<(u32, Pos, NodeId)> = None;
        for s in &self.map.stage {
            if state.object_at(s.counter).is_some() {
                continue;
            }
            let (Some(mine), Some(theirs), Some(feed)) = (
                pl.plan_cost(f.node, s.place_from),
                pl.plan_cost(onode, s.take_from),
                self.map.cost_to_any(s.take_from, &pots),
            ) else {
                continue;
            };
            let done = mine.max(theirs) + feed;
            if mine + 2 < direct && done + 2 < direct && best.is_none_or(|(b, _, _)| done < b) {
                best = Some((done, s.counter, s.place_from));
            }
        }
        let (_, counter, at) = best?;
        let p = &state.players[f.me];
        if pl.node(p.pos, p.facing) == Some(at) {
            self.handed.push((counter, state.timestep + 1));
        }
        Some(Intent::Use {
            feature: counter,
            at: Some(at),
        })
    }

    fn empty_handed(&mut self, state: &State, f: &Facts) -> Intent {
        let does_delivery = self.role != TaskRole::Ingredients;
        let does_ingredients = self.role != TaskRole::Delivery;
        let serving_reach = self
            .map
            .f
            .serving
            .iter()
            .any(|s| self.map.reachable(*s, f.comp));
        // Ingredient demand as this bot sees it.
        let ing_wanted = if !does_ingredients {
            0
        } else if f.reaches_pot {
            // Ingredients on reachable counters are sources for the current soups, but count as
            // already fetched for the next ones (or a bot would pick up what it just put down).
            let now = f.need_now.saturating_sub(f.others_ing);
            let future = if self.expert {
                f.need_future
                    .saturating_sub(f.others_ing + f.counter_ing_mine)
            } else {
                0
            };
            now.max(future)
        } else {
            // Passing side: keep one counter free for dishes (experts), count what is in transit.
            let need = if self.expert {
                f.need_future
            } else {
                f.need_now
            };
            let in_transit = f.others_ing + f.counter_ing_mine;
            let free = self
                .pass_counters(state, f, self.pot_comps(f, |_| true))
                .count() as u32;
            let room = if self.expert && does_delivery {
                free.saturating_sub(1)
            } else {
                free
            };
            if room == 0 {
                0
            } else {
                need.saturating_sub(in_transit)
            }
        };

        // 1. A soup on a counter, for someone who can serve it.
        if does_delivery && serving_reach {
            if let Some(i) = self.use_best(
                state,
                f,
                self.counters_with(state, f, |i| matches!(i, Item::Soup(_))),
            ) {
                return i;
            }
        }
        // 2. Dishes.
        let dish_intent = if does_delivery {
            self.dish_errand(state, f)
        } else {
            None
        };
        let start_cooking = if does_ingredients {
            self.use_best(
                state,
                f,
                f.pots
                    .iter()
                    .filter(|p| p.reach && p.status == PotStatus::Idle(3))
                    .map(|p| p.pos),
            )
        } else {
            None
        };
        let ready_somewhere = f.pots.iter().any(|p| p.status == PotStatus::Ready);
        if ready_somewhere || start_cooking.is_none() {
            if let Some(i) = dish_intent {
                if !(self.role == TaskRole::All
                    && ing_wanted > 0
                    && self.partner_should_fetch_dish(state, f))
                {
                    return i;
                }
            }
        }
        // 3. Start a full pot.
        if let Some(i) = start_cooking {
            return i;
        }
        // 4. Ingredients.
        if ing_wanted > 0 {
            if let Some(i) = self.ingredient_errand(state, f) {
                return i;
            }
        }
        if let Some(i) = dish_intent {
            return i;
        }
        // 5. Nothing to do: wait near where the next job starts.
        let m = &self.map;
        let home = if does_ingredients && !f.reaches_pot {
            m.ing_disp.first().copied()
        } else if self.role == TaskRole::Delivery {
            m.f.dish_dispensers.first().copied()
        } else {
            f.pots.iter().find(|p| p.reach).map(|p| p.pos)
        };
        match home {
            Some(h) if m.reachable(h, f.comp) => Intent::Wait(h),
            _ => Intent::Idle,
        }
    }

    /// Fetching a dish, if one is wanted now: the cheapest dispenser or counter dish.
    fn dish_errand(&self, state: &State, f: &Facts) -> Option<Intent> {
        let m = &self.map;
        let dispensers =
            m.f.dish_dispensers
                .iter()
                .copied()
                .filter(|d| m.reachable(*d, f.comp));
        if !f.reaches_pot {
            // Passing side: send a dish across when a soup is (nearly) under way and none is in transit.
            let in_transit =
                f.others_dish + self.counters_with(state, f, |i| *i == Item::Dish).count() as u32;
            let wanted = if self.expert {
                f.pending + f.nearly_full
            } else {
                f.pending
            };
            if wanted <= in_transit {
                return None;
            }
            return self.use_best(state, f, dispensers);
        }
        let counter_dishes: Vec<Pos> = self.counters_with(state, f, |i| *i == Item::Dish).collect();
        let (src, trip) = self.cheapest(
            state,
            f.me,
            dispensers.chain(counter_dishes.iter().copied()),
        )?;
        let mut wanted = 0u32;
        for p in f.pots.iter().filter(|p| p.reach) {
            match p.status {
                PotStatus::Ready => wanted += 1,
                PotStatus::Cooking => {
                    if !self.expert {
                        wanted += 1;
                    } else {
                        // Arrive as the soup finishes: the trip there and on to the pot.
                        let on = m
                            .planner
                            .goals_for(src)
                            .find_map(|g| m.cost_to_any(g, &[p.pos]));
                        if p.remaining <= trip + on.unwrap_or(0) + 2 {
                            wanted += 1;
                        }
                    }
                }
                _ => {}
            }
        }
        if wanted <= f.others_dish {
            return None;
        }
        Some(Intent::Use {
            feature: src,
            at: None,
        })
    }

    /// Fetching an ingredient: from a dispenser, or from a counter if this bot can reach a pot.
    fn ingredient_errand(&mut self, state: &State, f: &Facts) -> Option<Intent> {
        let stage_mode = self.expert
            && self.role == TaskRole::Ingredients
            && !self.map.stage.is_empty()
            && f.reaches_pot;
        if stage_mode {
            if self.phase == Phase::Stock && self.staged(state) >= self.stage_target(state) {
                self.phase = Phase::Feed;
            }
            if self.phase == Phase::Feed {
                let needy = f.pots.iter().any(|p| {
                    p.reach && matches!(p.status, PotStatus::Empty | PotStatus::Idle(0..=2))
                });
                let staged = self.map.stage.iter().copied().find(|s| {
                    state
                        .object_at(s.counter)
                        .is_some_and(|o| matches!(o.item, Item::Onion | Item::Tomato))
                });
                match staged {
                    Some(s) if needy => {
                        return Some(Intent::Use {
                            feature: s.counter,
                            at: Some(s.take_from),
                        })
                    }
                    _ => self.phase = Phase::Stock,
                }
            }
            let m = &self.map;
            return self.use_best(
                state,
                f,
                m.ing_disp
                    .iter()
                    .copied()
                    .filter(|d| m.reachable(*d, f.comp)),
            );
        }
        let m = &self.map;
        let dispensers = m
            .ing_disp
            .iter()
            .copied()
            .filter(|d| m.reachable(*d, f.comp));
        if !f.reaches_pot {
            return self.use_best(state, f, dispensers);
        }
        // Rank sources by the whole errand: to the source, then on to the nearest reachable pot.
        let pots: Vec<Pos> = f.pots.iter().filter(|p| p.reach).map(|p| p.pos).collect();
        let ing = m.ingredient;
        // Never take back what we just handed to the partner, nor (unless a pot needs it now) what
        // we just put down to free our hands.
        let now = state.timestep;
        let counter: Vec<Pos> = self
            .counters_with(state, f, |i| *i == ing)
            .filter(|c| !self.handed.iter().any(|(h, _)| h == c))
            .filter(|c| {
                f.need_now > f.others_ing
                    || !self
                        .set_down
                        .iter()
                        .any(|(h, t)| h == c && now.saturating_sub(*t) < SET_DOWN_MEMORY)
            })
            .collect();
        let mut best: Option<(u32, Pos)> = None;
        for src in dispensers.chain(counter.iter().copied()) {
            let Some((g, c)) = self.goal_cost(state, f.me, f.node, src) else {
                continue;
            };
            let on = m.cost_to_any(g, &pots).unwrap_or(0);
            if best.is_none_or(|(b, _)| c + on < b) {
                best = Some((c + on, src));
            }
        }
        best.map(|(_, feature)| Intent::Use { feature, at: None })
    }

    /// Full-task split between two empty-handed players: the one relatively closer to the dishes
    /// (compared with the ingredients) fetches the dish.
    fn partner_should_fetch_dish(&self, state: &State, f: &Facts) -> bool {
        if state.players.len() != 2 {
            return false;
        }
        let other = 1 - f.me;
        if state.players[other].held.is_some() {
            return false;
        }
        let m = &self.map;
        let ocomp = m.planner.component(state.players[other].pos);
        if ocomp != Some(f.comp) {
            return false;
        }
        // Whole errands: to the source, then on to the nearest pot.
        let pots: Vec<Pos> = f.pots.iter().map(|p| p.pos).collect();
        let errand = |who: usize, sources: &[Pos]| -> Option<i64> {
            let p = &state.players[who];
            let start = m.planner.node(p.pos, p.facing)?;
            sources
                .iter()
                .filter_map(|&s| {
                    let (g, c) = self.goal_cost(state, who, start, s)?;
                    Some(c as i64 + m.cost_to_any(g, &pots)? as i64)
                })
                .min()
        };
        let (Some(md), Some(mo), Some(od), Some(oo)) = (
            errand(f.me, &m.f.dish_dispensers),
            errand(f.me, &m.ing_disp),
            errand(other, &m.f.dish_dispensers),
            errand(other, &m.ing_disp),
        ) else {
            return false;
        };
        let (mine, theirs) = (md - mo, od - oo);
        theirs < mine || (theirs == mine && other < f.me)
    }
}
