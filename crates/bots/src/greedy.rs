//! The reference's `GreedyHumanModel` (kitchen-rules.md 4.3) on the [`MotionPlanner`].
//!
//! Goal logic, the reachability filter with its closest-feature fallback, the lowest-cost goal (first
//! in list order on ties), the successor-index path tie-break and `auto_unstuck` all follow the
//! reference, including its quirks: counters are never goals, so counter items are ignored; the
//! partially-full pot list is in CPython set order ([`crate::pyorder`]). Randomness (unstuck moves,
//! optional Boltzmann choices) comes from the episode RNG, so runs match the reference's behaviour,
//! not its numpy draws. On layouts whose only order is not three onions the reference asserts; this
//! port plays as if the order were three onions.
//!
//! One addition, on by default: [`crate::backoff`]. When its next move has been into the other chef
//! on three of the last eight steps, `greedy` steps aside off their way and waits for them to pass
//! (the reference keeps pressing, with only `auto_unstuck`'s random one-step moves, which look like
//! pressing from the other side); while a chef stands in the cell it wants it makes no random
//! unsticking move; and if the same chef has not moved through two back-offs it walks round them
//! when there is a way. None of this draws from the RNG. `greedy:backoff=false`
//! ([`GreedyOptions::reference`]) is the reference exactly; the oracle test
//! (`tests/it/greedy_oracle.rs`) checks that one (back-off changes some of its recorded choices).

mod shared;

pub use shared::GreedyShared;

use crate::backoff::BackOff;
use crate::planner::{MotionPlanner, NodeId};
use crate::{Agent, AgentRng};
use kitchen::{Action, Direction, Item, Kitchen, Pos, PotStatus, State, Tile, MAX_PLAYERS};
use rand::Rng as _;
use std::sync::Arc;

/// Options of the reference's constructor.
#[derive(Clone, Debug, PartialEq)]
pub struct GreedyOptions {
    /// `hl_boltzmann_rational` with `hl_temp`: sample the goal with probability ∝ exp(-cost × t).
    pub hl_temp: Option<f64>,
    /// `ll_boltzmann_rational` with `ll_temp`: once on the goal cell, sample the action with
    /// probability ∝ exp(-cost-after-action × t).
    pub ll_temp: Option<f64>,
    /// `auto_unstuck` (default true).
    pub auto_unstuck: bool,
    /// Back off when the other chef blocks the way ([`crate::backoff`]; not in the reference;
    /// default true).
    pub backoff: bool,
}

impl GreedyOptions {
    /// The reference's defaults exactly: no back-off.
    pub fn reference() -> GreedyOptions {
        GreedyOptions {
            backoff: false,
            ..GreedyOptions::default()
        }
    }
}

impl Default for GreedyOptions {
    fn default() -> GreedyOptions {
        GreedyOptions {
            hl_temp: None,
            ll_temp: None,
            auto_unstuck: true,
            backoff: true,
        }
    }
}

/// Feature cells of a kitchen in row-major order, as the reference's `terrain_pos_dict` lists them.
#[derive(Clone, Debug, Default)]
pub struct Features {
    /// `O` cells.
    pub onion_dispensers: Vec<Pos>,
    /// `T` cells.
    pub tomato_dispensers: Vec<Pos>,
    /// `D` cells.
    pub dish_dispensers: Vec<Pos>,
    /// `S` cells.
    pub serving: Vec<Pos>,
    /// `P` cells.
    pub pots: Vec<Pos>,
    /// `X` cells.
    pub counters: Vec<Pos>,
}

impl Features {
    /// Reads the feature lists from a kitchen.
    pub fn of(kitchen: &Kitchen) -> Features {
        Features {
            onion_dispensers: kitchen.positions(Tile::OnionDispenser).to_vec(),
            tomato_dispensers: kitchen.positions(Tile::TomatoDispenser).to_vec(),
            dish_dispensers: kitchen.positions(Tile::DishDispenser).to_vec(),
            serving: kitchen.positions(Tile::Serving).to_vec(),
            pots: kitchen.positions(Tile::Pot).to_vec(),
            counters: kitchen.positions(Tile::Counter).to_vec(),
        }
    }
}

/// The reference's greedy human model.
#[derive(Clone, Debug)]
pub struct Greedy {
    /// Terrain only, so agents of one terrain share it ([`Greedy::with_shared`]).
    shared: Arc<GreedyShared>,
    opts: GreedyOptions,
    /// Every chef's cell and facing on the last step (for `auto_unstuck`): the first `prev_len`
    /// entries (0: no step seen this episode). Inline, not on the heap: it is read every step.
    prev: [(Pos, Direction); MAX_PLAYERS],
    prev_len: usize,
    goals: Vec<NodeId>,
    /// What `goals` was listed for (`None`: nothing listed yet, or a kitchen with more than
    /// [`POTS_KEPT`] pots).
    goals_for: Option<GoalsKey>,
    /// Tests only: list the goals afresh on every step (the reference the kept list is checked
    /// against).
    #[cfg(test)]
    list_every_step: bool,
    /// Tests only: how many choices were read from the shared kept choices.
    #[cfg(test)]
    memo_hits: u64,
    pots_scratch: Vec<Pos>,
    /// Reused per decision: the pots in set order, then the empty ones.
    fillable: Vec<Pos>,
    /// Reused per decision: each pot's status, in `features.pots` order.
    pot_status: Vec<PotStatus>,
    /// This decision's situation (`None` on kitchens with more than [`POTS_KEPT`] pots).
    situation: Option<Situation>,
    backoff: BackOff,
}

impl Greedy {
    /// A greedy agent for `kitchen` (its planner uses no counter goals, as the reference's default).
    pub fn new(kitchen: &Kitchen, opts: GreedyOptions) -> Greedy {
        let planner = Arc::new(MotionPlanner::new(kitchen.layout(), &[]));
        Greedy::with_planner(kitchen, planner, opts)
    }

    /// A greedy agent for `kitchen` planning with `planner`, which other agents may share (many
    /// games of one layout need one planner, not one each). `planner` must be built as
    /// [`Greedy::new`] builds it: `MotionPlanner::new(kitchen.layout(), &[])`.
    ///
    /// Panics if `planner`'s terrain is not `kitchen`'s.
    pub fn with_planner(
        kitchen: &Kitchen,
        planner: Arc<MotionPlanner>,
        opts: GreedyOptions,
    ) -> Greedy {
        let backoff = Arc::new(crate::backoff::Terrain::new(kitchen));
        let shared = GreedyShared::new(kitchen, planner, backoff);
        Greedy::with_shared(kitchen, Arc::new(shared), opts)
    }

    /// A greedy agent for `kitchen` with its terrain's tables, which other greedies may share
    /// (the planner and the kept choices; see [`GreedyShared`]).
    ///
    /// Panics if `shared` is for another terrain than `kitchen`'s.
    pub fn with_shared(
        kitchen: &Kitchen,
        shared: Arc<GreedyShared>,
        opts: GreedyOptions,
    ) -> Greedy {
        assert!(
            shared.plans_for(kitchen),
            "greedy: the shared tables are for another layout"
        );
        Greedy {
            opts,
            prev: [(Pos::new(0, 0), Direction::North); MAX_PLAYERS],
            prev_len: 0,
            goals: Vec::new(),
            goals_for: None,
            #[cfg(test)]
            list_every_step: false,
            #[cfg(test)]
            memo_hits: 0,
            pots_scratch: Vec::new(),
            fillable: Vec::new(),
            pot_status: Vec::new(),
            situation: None,
            backoff: BackOff::without_may_enter().sharing(Arc::clone(&shared.backoff)),
            shared,
        }
    }

    /// How many times this agent backed off from the other chef this episode.
    pub fn backoffs(&self) -> u32 {
        self.backoff.count()
    }

    /// Remembers this step's positions for `auto_unstuck`; returns whether they equal the last
    /// step's.
    fn same_as_last(&mut self, state: &State) -> bool {
        // A kitchen has at most `MAX_PLAYERS` players.
        let n = state.players.len().min(MAX_PLAYERS);
        let prev = &mut self.prev[..n];
        if self.prev_len != n {
            for (a, p) in prev.iter_mut().zip(&state.players) {
                *a = (p.pos, p.facing);
            }
            self.prev_len = n;
            return false;
        }
        // Compared and overwritten in one pass.
        let mut same = true;
        for (a, p) in prev.iter_mut().zip(&state.players) {
            let now = (p.pos, p.facing);
            same &= *a == now;
            *a = now;
        }
        same
    }

    /// The planner this agent plans with.
    pub fn planner(&self) -> &MotionPlanner {
        &self.shared.planner
    }

    /// The reference's `ml_action`: the motion goals for the current state, already filtered.
    ///
    /// The list depends on the state only through its [`Situation`], so while that stays the same
    /// (most steps: nobody picked anything up and no soup finished) the last list is kept. Without
    /// `hl_temp`, when this situation's choice from `start` is kept in the shared choices, returns it (and
    /// `goals` may then be another start's list).
    fn motion_goals(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        start: NodeId,
    ) -> Option<Option<(NodeId, Action)>> {
        #[cfg(test)]
        if self.list_every_step {
            self.goals_for = None;
        }
        let n = state.players.len() as isize;
        let other = &state.players[(1 - me as isize).rem_euclid(n) as usize];
        let held = state.players[me].held;
        // Each pot's status once (each is a scan of the loose objects), not once per filter.
        let mut statuses = [PotStatus::Empty; POTS_KEPT];
        let pots = &self.shared.features.pots;
        if pots.len() <= POTS_KEPT {
            // The situation packed in one word (see `Situation`).
            let mut situation = self.shared.planner.component_of(start) as u64
                | (held_class(held) as u64) << 16
                | (matches!(other.held, Some(Item::Dish)) as u64) << 18;
            for (i, (s, p)) in statuses.iter_mut().zip(pots).enumerate() {
                *s = kitchen.pot_status(state, *p);
                situation |= (pot_code(*s) as u64) << (24 + 8 * i);
            }
            self.situation = Some(situation);
            #[cfg(test)]
            let lookup = self.opts.hl_temp.is_none() && !self.list_every_step;
            #[cfg(not(test))]
            let lookup = self.opts.hl_temp.is_none();
            if lookup {
                if let Some(choice) = self.shared.choices.get(situation, start) {
                    #[cfg(test)]
                    {
                        self.memo_hits += 1;
                    }
                    return Some(choice);
                }
            }
            if let Some(k) = self.goals_for.filter(|k| k.situation == situation) {
                match k.fallback_from {
                    None => return None,
                    Some(s) if s == start => return None,
                    // The situation lists no goal; only the fallback's answer depends on `start`.
                    Some(_) => {
                        self.fallback_goals(start);
                        self.goals_for = Some(GoalsKey {
                            situation,
                            fallback_from: Some(start),
                        });
                        return None;
                    }
                }
            }
            self.pot_status.clear();
            self.pot_status.extend_from_slice(&statuses[..pots.len()]);
            self.list_goals(state, me, start);
            let fallback_from = self.goals.is_empty().then_some(start);
            if fallback_from.is_some() {
                self.fallback_goals(start);
            }
            self.goals_for = Some(GoalsKey {
                situation,
                fallback_from,
            });
        } else {
            self.situation = None;
            self.pot_status.clear();
            self.pot_status
                .extend(pots.iter().map(|p| kitchen.pot_status(state, *p)));
            self.list_goals(state, me, start);
            self.goals_for = None;
            if self.goals.is_empty() {
                self.fallback_goals(start);
            }
        }
        None
    }

    /// The goals for the pot statuses in `pot_status` (empty when the fallback applies).
    fn list_goals(&mut self, state: &State, me: usize, start: NodeId) {
        let (planner, f, goals) = (&self.shared.planner, &self.shared.features, &mut self.goals);
        let scratch = &mut self.pots_scratch;
        goals.clear();
        scratch.clear();
        let n = state.players.len() as isize;
        let other = &state.players[(1 - me as isize).rem_euclid(n) as usize];
        let statuses = &self.pot_status;
        let pots_where = |scratch: &mut Vec<Pos>, want: PotStatus| {
            scratch.extend(
                f.pots
                    .iter()
                    .zip(statuses.iter())
                    .filter(|(_, s)| **s == want)
                    .map(|(p, _)| *p),
            );
        };
        // Each feature's goals valid from `start`, listed when the planner was built (the
        // reference lists every goal and then filters them by `is_valid_motion_start_goal_pair`).
        let push = |goals: &mut Vec<NodeId>, positions: &[Pos]| {
            for &p in positions {
                goals.extend_from_slice(planner.reachable_goals(start, p));
            }
        };
        match state.players[me].held {
            None => {
                let nearly_ready = statuses
                    .iter()
                    .any(|s| matches!(s, PotStatus::Ready | PotStatus::Cooking));
                let other_has_dish = matches!(other.held, Some(Item::Dish));
                if nearly_ready && !other_has_dish {
                    push(goals, &f.dish_dispensers);
                } else {
                    pots_where(scratch, PotStatus::Idle(3));
                    if !scratch.is_empty() {
                        push(goals, scratch);
                    } else {
                        push(goals, &f.onion_dispensers);
                    }
                }
            }
            Some(Item::Onion) | Some(Item::Tomato) => {
                pots_where(scratch, PotStatus::Idle(1));
                pots_where(scratch, PotStatus::Idle(2));
                let fillable = &mut self.fillable;
                fillable.clear();
                crate::pyorder::set_order_into(scratch, fillable);
                pots_where(fillable, PotStatus::Empty);
                push(goals, fillable);
            }
            Some(Item::Dish) => {
                pots_where(scratch, PotStatus::Ready);
                pots_where(scratch, PotStatus::Cooking);
                push(goals, scratch);
            }
            Some(Item::Soup(_)) => push(goals, &f.serving),
        }
    }

    /// The reference's `min_cost_to_feature` over the dispensers and pots, then that feature's
    /// goals valid from `start` (`fallback` lists just the valid goals, in order), into `goals`.
    fn fallback_goals(&mut self, start: NodeId) {
        let (planner, fallback, goals) =
            (&self.shared.planner, &self.shared.fallback, &mut self.goals);
        goals.clear();
        if let Some((_, feature)) = planner.min_cost_to_goals(start, fallback) {
            goals.extend(
                fallback
                    .iter()
                    .filter(|(g, f)| *f == feature && planner.distance(start, *g).is_some())
                    .map(|(g, _)| *g),
            );
        }
    }
}

/// How many pots' statuses a [`Situation`] holds (kitchens with more pots list their goals on every
/// step).
const POTS_KEPT: usize = 4;

/// Everything greedy's goal list (before the fallback) depends on, packed in one word: the start's
/// floor component (which goals are reachable; bits 0-15), what we hold ([`held_class`], bits
/// 16-17), whether the other chef holds a dish (bit 18), and each pot's status ([`pot_code`], in
/// `Features::pots` order, 8 bits each from bit 24; unused slots 0).
type Situation = u64;

/// A pot status as a distinct byte: 0 empty, 1 + n idle with n ingredients, 254 cooking, 255 ready
/// (an idle soup holds at most `kitchen::MAX_INGREDIENTS`, far below 253).
fn pot_code(s: PotStatus) -> u8 {
    match s {
        PotStatus::Empty => 0,
        PotStatus::Idle(n) => 1 + n.min(252),
        PotStatus::Cooking => 254,
        PotStatus::Ready => 255,
    }
}

/// What greedy's goal list was listed for: a situation, and when that lists no goal (so the
/// fallback's goals are used), the start node the fallback answered for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct GoalsKey {
    situation: Situation,
    fallback_from: Option<NodeId>,
}

/// What greedy's goal list makes of a held item: nothing, an ingredient, a dish or a soup.
fn held_class(held: Option<Item>) -> u8 {
    match held {
        None => 0,
        Some(Item::Onion) | Some(Item::Tomato) => 1,
        Some(Item::Dish) => 2,
        Some(Item::Soup(_)) => 3,
    }
}

/// The goals of greedy's fallback (see [`Greedy`]'s `fallback` field), from the planner it plans
/// with.
fn fallback_goals(planner: &MotionPlanner, f: &Features) -> Vec<(NodeId, Pos)> {
    let mut all = Vec::new();
    all.extend_from_slice(&f.onion_dispensers);
    all.extend_from_slice(&f.tomato_dispensers);
    all.extend_from_slice(&f.pots);
    all.extend_from_slice(&f.dish_dispensers);
    planner.feature_goals(&all)
}

/// Samples an index with probability ∝ exp(-cost × t) (the reference's Boltzmann choice).
fn boltzmann(costs: &[f64], t: f64, rng: &mut AgentRng) -> usize {
    let lo = costs.iter().cloned().fold(f64::INFINITY, f64::min);
    let w: Vec<f64> = costs.iter().map(|c| (-(c - lo) * t).exp()).collect();
    let total: f64 = w.iter().sum();
    let mut u = rng.gen::<f64>() * total;
    for (i, wi) in w.iter().enumerate() {
        if u < *wi {
            return i;
        }
        u -= wi;
    }
    costs.len() - 1
}

/// The reference's `auto_unstuck` choice: a uniformly random own action that would move this player
/// if everyone else stayed (only moves onto free floor qualify), or STAY if there is none.
pub fn unstuck_action(kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
    let p = state.players[me].pos;
    let floor = Direction::ALL
        .into_iter()
        .enumerate()
        .fold(0u8, |m, (k, d)| {
            m | u8::from(kitchen.tile(p.step(d)) == Tile::Floor) << k
        });
    unstuck_around(floor, state, p, rng)
}

impl Agent for Greedy {
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
        let a = self.choose(kitchen, state, me, rng);
        if self.opts.backoff {
            self.backoff.acted(state, me, a);
        }
        a
    }

    fn reset(&mut self) {
        self.prev_len = 0;
        self.goals_for = None;
        self.backoff.reset();
    }
}

impl Greedy {
    /// This step's action (see [`Agent::act`]).
    fn choose(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        rng: &mut AgentRng,
    ) -> Action {
        if self.opts.backoff {
            if let Some(a) = self.backoff.active(kitchen, state, me) {
                if self.opts.auto_unstuck {
                    self.same_as_last(state);
                }
                return a;
            }
        }
        let player = &state.players[me];
        let start = self
            .shared
            .planner
            .node(player.pos, player.facing)
            .expect("players stand on floor");
        let kept = self.motion_goals(kitchen, state, me, start);
        let (goal, mut action) = match (kept, self.opts.hl_temp) {
            (Some(None), _) => return Action::Stay,
            (Some(Some(choice)), _) => choice,
            _ if self.goals.is_empty() => {
                self.keep(start, None);
                return Action::Stay;
            }
            (None, Some(t)) => {
                let costs: Vec<f64> = self
                    .goals
                    .iter()
                    .map(|g| self.shared.planner.plan_cost(start, *g).unwrap_or(u32::MAX) as f64)
                    .collect();
                let g = self.goals[boltzmann(&costs, t, rng)];
                (
                    g,
                    self.shared
                        .planner
                        .first_action(start, g)
                        .unwrap_or(Action::Stay),
                )
            }
            (None, None) => {
                let (g, _) = self
                    .shared
                    .planner
                    .best_goal(start, &self.goals)
                    .expect("goals are valid");
                let choice = (
                    g,
                    self.shared
                        .planner
                        .first_action(start, g)
                        .unwrap_or(Action::Stay),
                );
                self.keep(start, Some(choice));
                choice
            }
        };
        if let Some(t) = self.opts.ll_temp {
            if self.shared.planner.pos_facing(goal).0 == player.pos {
                let costs: Vec<f64> = Action::ALL
                    .iter()
                    .map(|a| {
                        let (pos, facing) = moved(kitchen, player.pos, player.facing, *a);
                        let node = self.shared.planner.node(pos, facing).expect("floor");
                        self.shared
                            .planner
                            .plan_cost(node, goal)
                            .unwrap_or(u32::MAX) as f64
                    })
                    .collect();
                action = Action::ALL[boltzmann(&costs, t, rng)];
            }
        }
        if self.opts.backoff && self.backoff.stubborn(state).is_some() {
            // Someone who does not move stands where we backed off from twice: walk round them
            // (other players as walls) while there is a way; the planner still turns and interacts.
            let target = self.shared.planner.pos_facing(goal).0;
            if target != player.pos {
                if let Some(a) = self.backoff.detour(kitchen, state, me, target) {
                    action = a;
                }
            }
        }
        if self.opts.backoff {
            if let Some(d) = action.direction() {
                let next = player.pos.step(d);
                if let Some(a) = self.backoff.pressing(kitchen, state, me, next) {
                    if self.opts.auto_unstuck {
                        self.same_as_last(state);
                    }
                    return a;
                }
            }
        }
        // With back-off, a chef standing in the cell we want is the back-off's business: a random
        // step back and forth in front of them is what made the old greedy look like it was
        // pressing into them. (Waiting while nobody moves still jiggles, as in the reference.)
        let backoff_on = self.opts.backoff;
        let unstick = || {
            !backoff_on
                || action.direction().is_none_or(|d| {
                    let next = player.pos.step(d);
                    state.players.iter().all(|o| o.pos != next)
                })
        };
        if self.opts.auto_unstuck && self.same_as_last(state) && unstick() {
            action = unstuck_around(
                self.shared.floor_around[start as usize / 4],
                state,
                player.pos,
                rng,
            );
        }
        action
    }

    /// Keeps `choice` as this decision's situation's choice from `start` (when the situation is
    /// known and no `hl_temp` sampling is involved).
    fn keep(&mut self, start: NodeId, choice: Option<(NodeId, Action)>) {
        let (Some(situation), None) = (self.situation, self.opts.hl_temp) else {
            return;
        };
        self.shared.choices.put(situation, start, choice);
    }
}

/// [`unstuck_action`] for a player on `p`, with `floor_around` the floor-neighbour bits of `p`
/// (see [`Greedy`]'s `floor_around`).
#[inline]
fn unstuck_around(floor_around: u8, state: &State, p: Pos, rng: &mut AgentRng) -> Action {
    let mut options = [Action::Stay; 4];
    let mut n = 0;
    for (k, d) in Direction::ALL.into_iter().enumerate() {
        let q = p.step(d);
        if floor_around & 1 << k != 0 && !state.players.iter().any(|o| o.pos == q) {
            options[n] = Action::from_direction(d);
            n += 1;
        }
    }
    if n == 0 {
        Action::Stay
    } else {
        options[rng.gen_range(0..n)]
    }
}

/// The reference's `_move_if_direction` for one player, ignoring other players.
pub fn moved(kitchen: &Kitchen, pos: Pos, facing: Direction, a: Action) -> (Pos, Direction) {
    match a.direction() {
        None => (pos, facing),
        Some(d) => {
            let q = pos.step(d);
            if kitchen.tile(q) == Tile::Floor {
                (q, d)
            } else {
                (pos, d)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RandomAgent;
    use kitchen::StepInfo;
    use rand::SeedableRng;

    /// Greedy keeping its goal list while the situation is unchanged acts, step by step and draw
    /// by draw, as greedy listing its goals afresh every step: every shipped kitchen, every option
    /// set, partnered by greedy or by a random chef (who holds and drops things greedy does not
    /// expect), seats swapped.
    #[test]
    fn kept_goal_lists_act_as_lists_made_every_step() {
        let option_sets = [
            GreedyOptions::default(),
            GreedyOptions::reference(),
            GreedyOptions {
                hl_temp: Some(2.0),
                ll_temp: Some(1.0),
                ..GreedyOptions::default()
            },
            GreedyOptions {
                auto_unstuck: false,
                ..GreedyOptions::default()
            },
        ];
        let (mut kept_steps, mut memo_hits) = (0u64, 0u64);
        for name in layouts::builtin_names() {
            let kitchen = Kitchen::new(layouts::parse_builtin(name).unwrap().unwrap()).unwrap();
            let planner = Arc::new(MotionPlanner::new(kitchen.layout(), &[]));
            let terrain = || Arc::new(crate::backoff::Terrain::new(&kitchen));
            let wide = Arc::new(GreedyShared::new(&kitchen, Arc::clone(&planner), terrain()));
            let tiny = Arc::new(GreedyShared::with_slots(&kitchen, planner, terrain(), 1));
            for (k, opts) in option_sets.iter().enumerate() {
                for partner_random in [false, true] {
                    let seed = k as u64 * 2 + partner_random as u64;
                    let n = kitchen.num_players();
                    let mut fast: Vec<Option<Greedy>> = Vec::new();
                    // Every other run keeps its choices in a table of one slot per start node,
                    // so situations share slots (and a choice kept for another situation must
                    // not be read back). Either table is shared by every fast greedy of the
                    // layout: both seats, every option set, both partners.
                    let shared = match (k + partner_random as usize) % 2 {
                        0 => &wide,
                        _ => &tiny,
                    };
                    let mut slow: Vec<Option<Greedy>> = Vec::new();
                    let mut random: Vec<RandomAgent> = Vec::new();
                    for i in 0..n {
                        if partner_random && i == (seed as usize / 2) % n {
                            fast.push(None);
                            slow.push(None);
                        } else {
                            let g = Greedy::with_shared(&kitchen, Arc::clone(shared), opts.clone());
                            fast.push(Some(g));
                            let mut g = Greedy::new(&kitchen, opts.clone());
                            g.list_every_step = true;
                            slow.push(Some(g));
                        }
                        random.push(RandomAgent::new(true));
                    }
                    let mut rng = AgentRng::seed_from_u64(seed);
                    let mut state = kitchen.start_state();
                    let mut info = StepInfo::default();
                    let mut joint = vec![Action::Stay; n];
                    for t in 0..400 {
                        if t == 200 {
                            // A second episode: the kept choices outlive `reset`.
                            state = kitchen.start_state();
                            fast.iter_mut()
                                .chain(&mut slow)
                                .flatten()
                                .for_each(|g| g.reset());
                        }
                        for i in 0..n {
                            joint[i] = match (&mut fast[i], &mut slow[i]) {
                                (Some(f), Some(s)) => {
                                    let mut r2 = rng.clone();
                                    let a = f.act(&kitchen, &state, i, &mut rng);
                                    let b = s.act(&kitchen, &state, i, &mut r2);
                                    assert_eq!(a, b, "{name} options {k} step {t} seat {i}");
                                    assert!(r2 == rng, "{name} options {k} step {t}: draws differ");
                                    kept_steps += f.goals_for.is_some() as u64;
                                    assert_eq!(
                                        s.memo_hits, 0,
                                        "the every-step greedy kept a choice"
                                    );
                                    a
                                }
                                _ => random[i].act(&kitchen, &state, i, &mut rng),
                            };
                        }
                        kitchen.step(&mut state, &joint, &mut info);
                    }
                    memo_hits += fast.iter().flatten().map(|g| g.memo_hits).sum::<u64>();
                }
            }
        }
        assert!(
            kept_steps > 10_000,
            "the kept list was used on {kept_steps} steps"
        );
        // The kept choices (goal and first action per start node) are exercised too.
        assert!(
            memo_hits > 5_000,
            "kept choices were read {memo_hits} times"
        );
    }

    /// The actions of one game of greedies (and a random chef in seat 1 for odd seeds), each
    /// greedy built by `greedy`.
    fn game_actions(
        kitchen: &Kitchen,
        seed: u64,
        steps: u32,
        greedy: &dyn Fn() -> Greedy,
    ) -> Vec<Action> {
        let n = kitchen.num_players();
        let mut agents: Vec<Box<dyn Agent>> = (0..n)
            .map(|i| -> Box<dyn Agent> {
                if seed % 2 == 1 && i == 1 {
                    Box::new(RandomAgent::new(true))
                } else {
                    Box::new(greedy())
                }
            })
            .collect();
        let mut rng = AgentRng::seed_from_u64(seed);
        let mut state = kitchen.start_state();
        let mut info = StepInfo::default();
        let mut joint = vec![Action::Stay; n];
        let mut out = Vec::new();
        for _ in 0..steps {
            for (i, a) in agents.iter_mut().enumerate() {
                joint[i] = a.act(kitchen, &state, i, &mut rng);
            }
            out.extend_from_slice(&joint);
            kitchen.step(&mut state, &joint, &mut info);
        }
        out
    }

    /// Greedies that share their terrain's tables with greedies on another thread, writing and
    /// reading the same kept choices and fields at once, play the games that greedies with tables
    /// of their own play: every shipped kitchen, two threads, many games each, with the choice
    /// table full size and at one slot per start node (situations evicting each other).
    #[test]
    fn greedies_sharing_tables_across_threads_play_the_games_of_greedies_alone() {
        for name in layouts::builtin_names() {
            let kitchen = Kitchen::new(layouts::parse_builtin(name).unwrap().unwrap()).unwrap();
            let alone: Vec<Vec<Action>> = (0..8)
                .map(|seed| {
                    game_actions(&kitchen, seed, 300, &|| {
                        Greedy::new(&kitchen, GreedyOptions::default())
                    })
                })
                .collect();
            for per_start in [1, shared::SLOTS_PER_START] {
                let planner = Arc::new(MotionPlanner::new(kitchen.layout(), &[]));
                let terrain = Arc::new(crate::backoff::Terrain::new(&kitchen));
                let shared = GreedyShared::with_slots(&kitchen, planner, terrain, per_start);
                let shared = Arc::new(shared);
                let make =
                    || Greedy::with_shared(&kitchen, Arc::clone(&shared), GreedyOptions::default());
                std::thread::scope(|scope| {
                    let runs: Vec<_> = (0..2u64)
                        .map(|t| {
                            let (kitchen, make, alone) = (&kitchen, &make, &alone);
                            scope.spawn(move || {
                                // Each thread plays every game, in another order.
                                for k in 0..8u64 {
                                    let seed = if t == 0 { k } else { 7 - k };
                                    let got = game_actions(kitchen, seed, 300, make);
                                    assert!(
                                        got == alone[seed as usize],
                                        "{name}: game {seed} on thread {t}, {per_start} slots"
                                    );
                                }
                            })
                        })
                        .collect();
                    for r in runs {
                        r.join().expect("a thread's games matched");
                    }
                });
            }
        }
    }

    /// The unstick move read from the kept floor-neighbour bits is `unstuck_action`'s, draw for
    /// draw, for every chef on every step of real games on every shipped kitchen.
    #[test]
    fn kept_floor_bits_unstick_as_unstuck_action() {
        let mut moves = 0u64;
        for name in layouts::builtin_names() {
            let kitchen = Kitchen::new(layouts::parse_builtin(name).unwrap().unwrap()).unwrap();
            let g = Greedy::new(&kitchen, GreedyOptions::default());
            let n = kitchen.num_players();
            let mut agents: Vec<RandomAgent> = (0..n).map(|_| RandomAgent::new(true)).collect();
            let mut rng = AgentRng::seed_from_u64(11);
            let mut state = kitchen.start_state();
            let mut info = StepInfo::default();
            let mut joint = vec![Action::Stay; n];
            for t in 0..500 {
                for (me, p) in state.players.iter().enumerate() {
                    let cell = g.planner().cell_index(p.pos).expect("on floor");
                    let (mut r1, mut r2) = (rng.clone(), rng.clone());
                    let a = unstuck_around(g.shared.floor_around[cell], &state, p.pos, &mut r1);
                    let b = unstuck_action(&kitchen, &state, me, &mut r2);
                    assert_eq!(a, b, "{name} step {t} seat {me}");
                    assert!(r1 == r2, "{name} step {t} seat {me}: draws differ");
                    moves += (a != Action::Stay) as u64;
                }
                for (i, a) in agents.iter_mut().enumerate() {
                    joint[i] = a.act(&kitchen, &state, i, &mut rng);
                }
                kitchen.step(&mut state, &joint, &mut info);
            }
        }
        assert!(moves > 1000, "only {moves} unstick moves");
    }
}
