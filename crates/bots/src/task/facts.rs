//! What a task bot sees each step (pots, items in play, who holds what) and the cost helpers its
//! decisions are made of: goal choice with penalties for occupied cells, and counter queries.

use super::{Intent, TaskBot};
use crate::planner::NodeId;
use kitchen::{Item, Kitchen, Pos, PotStatus, State};

/// Extra cost for a goal cell another player stands on, using the same feature.
const OCCUPIED_PENALTY: u32 = 6;

/// Cost discount for the feature this bot was heading for last step.
const STICKY_BONUS: u32 = 2;

/// One pot as a bot sees it this step.
#[derive(Copy, Clone, Debug)]
pub(super) struct PotFact {
    pub(super) pos: Pos,
    pub(super) status: PotStatus,
    /// Ticks until ready (0 unless cooking).
    pub(super) remaining: u32,
    /// Whether this bot can reach it.
    pub(super) reach: bool,
}

/// What a bot knows about the current step.
pub(super) struct Facts {
    pub(super) me: usize,
    pub(super) node: NodeId,
    pub(super) comp: u16,
    pub(super) pots: Vec<PotFact>,
    /// Whether this bot can reach any pot.
    pub(super) reaches_pot: bool,
    /// Ingredients missing from pots that are empty or idle and not full.
    pub(super) need_now: u32,
    /// The same, counting cooking and ready pots as needing a whole next soup.
    pub(super) need_future: u32,
    /// Ingredients held by other players.
    pub(super) others_ing: u32,
    /// Dishes held by other players.
    pub(super) others_dish: u32,
    /// Ingredients on counters this bot can reach.
    pub(super) counter_ing_mine: u32,
    /// Ingredients on counters this bot cannot reach (on their way to someone else).
    pub(super) counter_ing_other: u32,
    /// Dishes on counters this bot can reach.
    pub(super) counter_dish_mine: u32,
    /// Soups cooking or ready.
    pub(super) pending: u32,
    /// Pots holding at least two idle ingredients.
    pub(super) nearly_full: u32,
}

impl TaskBot {
    pub(super) fn facts(&self, kitchen: &Kitchen, state: &State, me: usize) -> Facts {
        let m = &self.map;
        let p = &state.players[me];
        let node = m
            .planner
            .node(p.pos, p.facing)
            .expect("players stand on floor");
        let comp = m.planner.component(p.pos).expect("floor");
        let mut pots = Vec::with_capacity(m.f.pots.len());
        let (mut need_now, mut need_future, mut pending, mut nearly_full) = (0, 0, 0, 0);
        let max = kitchen.max_ingredients().min(3) as u32;
        for &pos in &m.f.pots {
            let status = kitchen.pot_status(state, pos);
            let mut remaining = 0;
            match status {
                PotStatus::Empty => {
                    need_now += max;
                    need_future += max;
                }
                PotStatus::Idle(n) => {
                    let missing = max.saturating_sub(n as u32);
                    need_now += missing;
                    need_future += missing;
                    if n >= 2 {
                        nearly_full += 1;
                    }
                }
                PotStatus::Cooking | PotStatus::Ready => {
                    need_future += max;
                    pending += 1;
                    if let Some(kitchen::Object {
                        item: Item::Soup(s),
                        ..
                    }) = state.object_at(pos)
                    {
                        remaining = kitchen
                            .cook_time(s)
                            .saturating_sub(s.cooking_tick.max(0) as u32);
                    }
                }
            }
            pots.push(PotFact {
                pos,
                status,
                remaining,
                reach: m.reachable(pos, comp),
            });
        }
        let reaches_pot = pots.iter().any(|f| f.reach);
        let is_ing = |i: &Item| matches!(i, Item::Onion | Item::Tomato);
        let mut f = Facts {
            me,
            node,
            comp,
            pots,
            reaches_pot,
            need_now,
            need_future,
            others_ing: 0,
            others_dish: 0,
            counter_ing_mine: 0,
            counter_ing_other: 0,
            counter_dish_mine: 0,
            pending,
            nearly_full,
        };
        for (i, o) in state.players.iter().enumerate() {
            if i == me {
                continue;
            }
            match &o.held {
                Some(it) if is_ing(it) => f.others_ing += 1,
                Some(Item::Dish) => f.others_dish += 1,
                _ => {}
            }
        }
        for o in &state.objects {
            if m.tile(o.pos) != kitchen::Tile::Counter {
                continue;
            }
            let mine = m.reachable(o.pos, comp);
            match o.item {
                ref it if is_ing(it) && mine => f.counter_ing_mine += 1,
                ref it if is_ing(it) => f.counter_ing_other += 1,
                Item::Dish if mine => f.counter_dish_mine += 1,
                _ => {}
            }
        }
        f
    }

    /// The cheapest goal of `feature` reachable by `me` (occupied goal cells cost extra).
    pub(super) fn best_goal(&self, state: &State, me: usize, feature: Pos) -> Option<NodeId> {
        let p = &state.players[me];
        let start = self.map.planner.node(p.pos, p.facing)?;
        self.goal_cost(state, me, start, feature).map(|(g, _)| g)
    }

    pub(super) fn goal_cost(
        &self,
        state: &State,
        me: usize,
        start: NodeId,
        feature: Pos,
    ) -> Option<(NodeId, u32)> {
        let pl = &self.map.planner;
        let me_is_self = me == self.me.get();
        let mut best: Option<(NodeId, u32)> = None;
        for g in pl.goals_for(feature) {
            let Some(mut c) = pl.plan_cost(start, g) else {
                continue;
            };
            // A goal cell someone stands on costs extra; more if they face the feature (they are
            // using it and will stay), and much more once we are stuck waiting for it.
            let (cell, dir) = pl.pos_facing(g);
            if let Some(o) = state
                .players
                .iter()
                .enumerate()
                .find(|(i, o)| *i != me && o.pos == cell)
            {
                c += if o.1.facing == dir {
                    OCCUPIED_PENALTY
                } else {
                    OCCUPIED_PENALTY / 2
                };
                let avoided = self
                    .avoid
                    .iter()
                    .any(|(p, until)| *p == cell && state.timestep < *until);
                if me_is_self && avoided {
                    c += 4 * OCCUPIED_PENALTY;
                }
            }
            // Hysteresis: sticking with last step's target avoids flip-flopping between equals.
            if me_is_self && self.last_feature.get() == Some(feature) {
                c = c.saturating_sub(STICKY_BONUS);
            }
            if best.is_none_or(|(_, b)| c < b) {
                best = Some((g, c));
            }
        }
        best
    }

    /// The cheapest feature among `features` for player `who`, with its cost.
    pub(super) fn cheapest(
        &self,
        state: &State,
        who: usize,
        features: impl IntoIterator<Item = Pos>,
    ) -> Option<(Pos, u32)> {
        let p = &state.players[who];
        let start = self.map.planner.node(p.pos, p.facing)?;
        let mut best: Option<(Pos, u32)> = None;
        for feat in features {
            if let Some((_, c)) = self.goal_cost(state, who, start, feat) {
                if best.is_none_or(|(_, b)| c < b) {
                    best = Some((feat, c));
                }
            }
        }
        best
    }

    pub(super) fn use_best(
        &self,
        state: &State,
        f: &Facts,
        features: impl IntoIterator<Item = Pos>,
    ) -> Option<Intent> {
        self.cheapest(state, f.me, features)
            .map(|(feature, _)| Intent::Use { feature, at: None })
    }

    /// Counters holding an item matching `pred`, reachable by `me`.
    pub(super) fn counters_with<'a>(
        &'a self,
        state: &'a State,
        f: &'a Facts,
        pred: impl Fn(&Item) -> bool + 'a,
    ) -> impl Iterator<Item = Pos> + 'a {
        state
            .objects
            .iter()
            .filter(move |o| self.map.tile(o.pos) == kitchen::Tile::Counter && pred(&o.item))
            .map(|o| o.pos)
            .filter(move |p| self.map.reachable(*p, f.comp))
    }

    /// Empty counters reachable by `me` that also touch a component in `toward` (a bitmask).
    pub(super) fn pass_counters<'a>(
        &'a self,
        state: &'a State,
        f: &'a Facts,
        toward: u64,
    ) -> impl Iterator<Item = Pos> + 'a {
        let mine = 1u64 << f.comp.min(63);
        self.map
            .counter_comps
            .iter()
            .filter(move |(_, mask)| mask & mine != 0 && mask & toward & !mine != 0)
            .map(|(c, _)| *c)
            .filter(move |c| state.object_at(*c).is_none())
    }

    pub(super) fn empty_counters<'a>(
        &'a self,
        state: &'a State,
        f: &'a Facts,
    ) -> impl Iterator<Item = Pos> + 'a {
        let mine = 1u64 << f.comp.min(63);
        self.map
            .counter_comps
            .iter()
            .filter(move |(_, mask)| mask & mine != 0)
            .map(|(c, _)| *c)
            .filter(move |c| state.object_at(*c).is_none())
    }

    /// Components from which some pot matching `pred` can be used.
    pub(super) fn pot_comps(&self, f: &Facts, pred: impl Fn(&PotFact) -> bool) -> u64 {
        f.pots
            .iter()
            .filter(|p| pred(p))
            .fold(0, |m, p| m | self.map.comps_of(p.pos))
    }

    /// Whether every goal cell of `feature` we could use is taken by someone we got stuck behind.
    pub(super) fn blocked(&self, state: &State, me: usize, feature: Pos) -> bool {
        let pl = &self.map.planner;
        let Some(comp) = pl.component(state.players[me].pos) else {
            return true;
        };
        let now = state.timestep;
        pl.goals_for(feature)
            .map(|g| pl.pos_facing(g).0)
            .filter(|c| pl.component(*c) == Some(comp))
            .all(|c| {
                self.avoid.iter().any(|(p, until)| *p == c && now < *until)
                    && state
                        .players
                        .iter()
                        .enumerate()
                        .any(|(i, o)| i != me && o.pos == c)
            })
    }
}
