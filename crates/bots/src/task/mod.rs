//! Our own task bots, which unlike the reference's greedy agent also use counters: they pass items
//! across a counter to a partner who can reach what they cannot, and pick items up from counters.
//!
//! One engine, [`TaskBot`], plays three roles:
//! - [`TaskRole::Ingredients`]: fetch ingredients, fill pots, start cooking; never touch dishes or soups.
//! - [`TaskRole::Delivery`]: fetch dishes, take soups from pots, serve; never touch ingredients.
//! - [`TaskRole::All`] (expert only): whatever the team needs next, watching the partner (no second dish
//!   when the partner holds one, dish-versus-ingredient split by relative distance, staging an
//!   ingredient on a counter for an idle partner on the pot side).
//!
//! The plain role bots do their sub-skill straightforwardly (one item at a time, a dish only once a
//! soup is cooking). The experts play it as well as we could make them: ingredients for the next
//! soup are fetched while one cooks, a dish is fetched so that it arrives as the soup finishes, and on
//! kitchens where a counter is a shortcut between the dispenser side and the pot side (see
//! [`map::Map::stage`]) the ingredients expert stocks several ingredients on it, walks round once and
//! feeds the pot from the counter. All bots move with [`nav`]: other players are obstacles, the less
//! urgent player yields in corridors, a stuck detector makes a random unsticking move, and a bot
//! that keeps wanting a cell someone else holds backs off out of their way ([`crate::backoff`]).

mod decide;
mod facts;
pub mod map;
pub mod nav;

use crate::{Agent, AgentRng};
use kitchen::{Action, Kitchen, Pos, State};
use map::Map;
use nav::Nav;

/// Which part of the task a [`TaskBot`] does.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TaskRole {
    /// Fetch ingredients, fill pots, start cooking.
    Ingredients,
    /// Fetch dishes, take soup from pots, serve.
    Delivery,
    /// Everything, adapting to the partner.
    All,
}

/// What the bot wants to do this step.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Intent {
    /// Walk to a goal of `feature` (or exactly `at`) and interact with it.
    Use {
        /// The tile to interact with.
        feature: Pos,
        /// A specific goal node to use, if the side matters.
        at: Option<crate::NodeId>,
    },
    /// Stand near `feature`, out of the way, and wait.
    Wait(Pos),
    /// Nothing to do: stay, or step out of the way.
    Idle,
}

/// Phase of the ingredients expert's stage-then-feed strategy.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Phase {
    /// Putting ingredients on the stage counters from the dispenser side.
    Stock,
    /// Taking them from the pot side into the pots.
    Feed,
}

/// A scripted bot for one role (see the module docs).
#[derive(Clone, Debug)]
pub struct TaskBot {
    map: Map,
    role: TaskRole,
    expert: bool,
    nav: Nav,
    phase: Phase,
    /// Counters this bot staged an item on for its partner, and when.
    handed: Vec<(Pos, u32)>,
    /// Cells we got stuck behind someone on, avoided as goal cells until the given timestep.
    avoid: Vec<(Pos, u32)>,
    /// Counters where we put an ingredient down to free our hands, and when.
    set_down: Vec<(Pos, u32)>,
    /// Set when the partner ignored an item staged for it: stop staging for it this episode.
    partner_ignores_staging: bool,
    /// The feature last step's intent was about (for hysteresis in goal choice).
    last_feature: std::cell::Cell<Option<Pos>>,
    /// The player index this bot is playing this step.
    me: std::cell::Cell<usize>,
}

impl TaskBot {
    /// A bot for `kitchen` playing `role`; `expert` picks the expert behaviour (always on for
    /// [`TaskRole::All`]).
    pub fn new(kitchen: &Kitchen, role: TaskRole, expert: bool) -> TaskBot {
        TaskBot::with_map(Map::new(kitchen), role, expert)
    }

    /// [`TaskBot::new`] planning with `planner`, which other agents may share; it must be
    /// `MotionPlanner::with_all_counters(kitchen.layout())`.
    ///
    /// Panics if it is not.
    pub fn with_planner(
        kitchen: &Kitchen,
        planner: std::sync::Arc<crate::MotionPlanner>,
        role: TaskRole,
        expert: bool,
    ) -> TaskBot {
        TaskBot::with_map(Map::with_planner(kitchen, planner), role, expert)
    }

    /// This bot with its back-off searching `terrain`, which the other agents of the terrain may
    /// share (see [`crate::backoff::Terrain`]).
    pub fn sharing(mut self, terrain: std::sync::Arc<crate::backoff::Terrain>) -> TaskBot {
        self.nav.backoff = std::mem::take(&mut self.nav.backoff).sharing(terrain);
        self
    }

    fn with_map(map: Map, role: TaskRole, expert: bool) -> TaskBot {
        TaskBot {
            map,
            role,
            expert: expert || role == TaskRole::All,
            nav: Nav::default(),
            phase: Phase::Stock,
            handed: Vec::new(),
            set_down: Vec::new(),
            avoid: Vec::new(),
            partner_ignores_staging: false,
            last_feature: std::cell::Cell::new(None),
            me: std::cell::Cell::new(usize::MAX),
        }
    }

    /// The role this bot plays.
    pub fn role(&self) -> TaskRole {
        self.role
    }

    /// The static knowledge the bot plans with (planner, stage counters, ...).
    pub fn map(&self) -> &Map {
        &self.map
    }
}

impl Agent for TaskBot {
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
        let player = &state.players[me];
        self.nav.observe(player.pos);
        let a = self.choose(kitchen, state, me, rng);
        self.nav.backoff.acted(state, me, a);
        a
    }

    fn reset(&mut self) {
        self.nav.reset();
        self.phase = Phase::Stock;
        self.handed.clear();
        self.set_down.clear();
        self.avoid.clear();
        self.partner_ignores_staging = false;
        self.last_feature.set(None);
    }
}

impl TaskBot {
    /// This step's action (see [`Agent::act`]).
    fn choose(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        rng: &mut AgentRng,
    ) -> Action {
        let player = &state.players[me];
        if let Some(a) = self.nav.backoff.active(kitchen, state, me) {
            return a;
        }
        let intent = self.decide(kitchen, state, me);
        match intent {
            Intent::Use { feature, at } => {
                let goal = at.or_else(|| self.best_goal(state, me, feature));
                match goal {
                    Some(g) => self.nav.go(&self.map, kitchen, state, me, g, true, rng),
                    None => Action::Stay,
                }
            }
            Intent::Wait(feature) => {
                let near = self
                    .best_goal(state, me, feature)
                    .map(|g| self.map.planner.pos_facing(g).0)
                    .unwrap_or(player.pos);
                let spot = self.nav.parking(&self.map, state, me, near);
                self.nav
                    .go_to_cell(&self.map, kitchen, state, me, spot, rng)
            }
            Intent::Idle => {
                let spot = self.nav.parking(&self.map, state, me, player.pos);
                self.nav
                    .go_to_cell(&self.map, kitchen, state, me, spot, rng)
            }
        }
    }
}
