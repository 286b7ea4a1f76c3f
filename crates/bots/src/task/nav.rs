//! Getting to a goal without walking into the partner: BFS over floor cells with other players as
//! obstacles, a fallback to the reference path, yielding in corridors, a stuck detector, and
//! [`crate::backoff`]: after three steps of wanting the cell someone else stands in (or is stepping
//! into), the bot backs off to a cell off their way and waits for them to pass. Before back-off,
//! these bots deadlocked against a person who does not yield: the yielding rule gave way only to a
//! *more urgent* player (by held item, then seat), so a bot carrying a dish waited for an
//! empty-handed person forever, and the stuck detector's random one-step moves just shuttled it back
//! and forth in front of them. A person who stands still through two back-offs is walked round if
//! there is any way round (no detour limit).

use super::map::Map;
use crate::backoff::BackOff;
use crate::greedy::unstuck_action;
use crate::planner::NodeId;
use crate::AgentRng;
use kitchen::{Action, Direction, Item, Kitchen, Pos, State};
use rand::Rng as _;

/// Unreachable in a cell BFS.
const FAR: u16 = u16::MAX;

/// How many extra steps a detour around another player may cost before we wait instead.
const DETOUR_SLACK: u16 = 5;

/// Steps without moving (while wanting to move) before a random unsticking move.
const STUCK_LIMIT: u32 = 3;

/// Movement memory and scratch buffers.
#[derive(Clone, Debug, Default)]
pub struct Nav {
    dist_free: Vec<u16>,
    dist_blocked: Vec<u16>,
    queue: Vec<u16>,
    last_pos: Option<Pos>,
    /// Consecutive steps we wanted to move but did not.
    pub stuck: u32,
    wanted_move: bool,
    /// Our last four positions, newest first (to spot back-and-forth livelocks).
    history: [Option<Pos>; 4],
    /// Last parking spot, kept while it stays free so idle bots do not chase a moving target.
    parked: Option<Pos>,
    /// Backing off from someone who blocks the way.
    pub backoff: BackOff,
}

/// The planner cell indices of every player but `me` (players off the floor grid are left out).
fn other_cells(map: &Map, state: &State, me: usize) -> Vec<usize> {
    state
        .players
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != me)
        .filter_map(|(_, o)| map.planner.cell_index(o.pos))
        .collect()
}

/// The parking score of cell index `c` at free-path distance `d` (lower is better): a crowded cell
/// costs three steps per unit of crowding, so idle bots park out of the way rather than close by.
fn parking_score(map: &Map, c: usize, d: u16) -> u32 {
    d as u32 + 3 * map.crowding[c] as u32
}

/// How much a held item makes a player's errand urgent (who goes first in a corridor).
fn urgency(item: Option<Item>) -> u8 {
    match item {
        Some(Item::Soup(_)) => 3,
        Some(Item::Dish) => 2,
        Some(_) => 1,
        None => 0,
    }
}

impl Nav {
    /// Call once per step before moving: updates the stuck counter.
    pub fn observe(&mut self, pos: Pos) {
        if self.wanted_move && self.last_pos == Some(pos) {
            self.stuck += 1;
        } else {
            self.stuck = 0;
        }
        self.last_pos = Some(pos);
        self.wanted_move = false;
        self.history.rotate_right(1);
        self.history[0] = Some(pos);
    }

    /// Whether we have been stepping back and forth between two cells (A, B, A, B).
    fn oscillating(&self) -> bool {
        let h = &self.history;
        h.iter().all(Option::is_some) && h[0] == h[2] && h[1] == h[3] && h[0] != h[1]
    }

    /// Forgets the episode.
    pub fn reset(&mut self) {
        self.last_pos = None;
        self.stuck = 0;
        self.wanted_move = false;
        self.history = [None; 4];
        self.parked = None;
        self.backoff.reset();
    }

    /// Cell BFS from `target` over floor; cells in `blocked` are walls. Writes into `out`.
    fn bfs(&mut self, map: &Map, target: usize, blocked: &[usize], blocked_run: bool) {
        let p = &map.planner;
        let n = p.cells().len();
        let out = if blocked_run {
            &mut self.dist_blocked
        } else {
            &mut self.dist_free
        };
        out.clear();
        out.resize(n, FAR);
        self.queue.clear();
        // The target itself is never an obstacle: whoever stands there may leave, and we want to get
        // next to it meanwhile.
        out[target] = 0;
        self.queue.push(target as u16);
        let mut head = 0;
        while head < self.queue.len() {
            let c = self.queue[head] as usize;
            head += 1;
            for d in Direction::ALL {
                if let Some(nb) = p.cell_index(p.cells()[c].step(d)) {
                    if out[nb] == FAR && !blocked.contains(&nb) {
                        out[nb] = out[c] + 1;
                        self.queue.push(nb as u16);
                    }
                }
            }
        }
    }

    /// The action that brings player `me` closer to standing on `goal`'s cell facing its way, then
    /// INTERACT (if `interact`) or STAY once there.
    #[allow(clippy::too_many_arguments)]
    pub fn go(
        &mut self,
        map: &Map,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        goal: NodeId,
        interact: bool,
        rng: &mut AgentRng,
    ) -> Action {
        let p = &map.planner;
        let player = &state.players[me];
        let (gpos, gdir) = p.pos_facing(goal);
        if player.pos == gpos {
            if player.facing == gdir {
                return if interact {
                    Action::Interact
                } else {
                    Action::Stay
                };
            }
            return Action::from_direction(gdir);
        }
        self.go_to_cell(map, kitchen, state, me, gpos, rng)
    }

    /// One step towards floor cell `target` (STAY if already there).
    pub fn go_to_cell(
        &mut self,
        map: &Map,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        target: Pos,
        rng: &mut AgentRng,
    ) -> Action {
        let p = &map.planner;
        let player = &state.players[me];
        if player.pos == target {
            return Action::Stay;
        }
        let (Some(tc), Some(mc)) = (p.cell_index(target), p.cell_index(player.pos)) else {
            return Action::Stay;
        };
        let others = other_cells(map, state, me);
        self.bfs(map, tc, &[], false);
        self.bfs(map, tc, &others, true);
        let free = self.dist_free[mc];
        if free == FAR {
            return Action::Stay;
        }
        self.wanted_move = true;
        if self.stuck >= STUCK_LIMIT {
            self.stuck = 0;
            return unstuck_action(kitchen, state, me, rng);
        }
        if self.oscillating() {
            // A livelock with another player mirroring us: break the symmetry at random.
            self.history = [None; 4];
            return if rng.gen_bool(0.5) {
                Action::Stay
            } else {
                unstuck_action(kitchen, state, me, rng)
            };
        }
        let blocked = self.dist_blocked[mc];
        // Round someone who does not move, however long the way round.
        let slack = if self.backoff.stubborn(state).is_some() {
            FAR / 2
        } else {
            DETOUR_SLACK
        };
        if blocked != FAR && blocked <= free.saturating_add(slack) {
            let step = self.descend(map, player.pos, true, &others);
            // The target cell itself is taken, and we stand next to it: wanting it is pressing.
            if step == Action::Stay && free == 1 {
                if let Some(a) = self.backoff.pressing(kitchen, state, me, target) {
                    return a;
                }
            }
            // Two players trying to enter the same cell collide and neither moves; after one such
            // bump the less urgent one lets the other in.
            if let Some(d) = step.direction() {
                let ahead = player.pos.step(d);
                if let Some(a) = self.backoff.pressing(kitchen, state, me, ahead) {
                    return a;
                }
                if self.gives_way(state, me, ahead) {
                    return Action::Stay;
                }
            }
            return step;
        }
        // The way is through another player: the less urgent one steps aside, the other waits;
        // whoever keeps wanting the cell someone else holds backs off.
        let next = self.descend(map, player.pos, false, &[]);
        let Some(d) = next.direction() else {
            return Action::Stay;
        };
        let ahead = player.pos.step(d);
        if let Some(a) = self.backoff.pressing(kitchen, state, me, ahead) {
            return a;
        }
        match state.players.iter().position(|o| o.pos == ahead) {
            None if self.gives_way(state, me, ahead) => Action::Stay,
            None => next,
            Some(j) => {
                // Head-on (they face us): the less urgent one steps aside. Otherwise wait for them.
                let other = &state.players[j];
                let head_on = other.pos.step(other.facing) == player.pos;
                let mine = (urgency(player.held), std::cmp::Reverse(me));
                let theirs = (urgency(other.held), std::cmp::Reverse(j));
                if head_on && mine < theirs && ahead != target {
                    self.step_aside(map, state, me, &others)
                } else {
                    Action::Stay
                }
            }
        }
    }

    /// Whether a more urgent player next to `ahead` is facing it (about to step in): then we do not
    /// contest the cell, since two players entering one cell collide and neither moves. One who
    /// has stood so idle while the cell was free is not about to step in ([`BackOff::may_enter`]).
    fn gives_way(&self, state: &State, me: usize, ahead: Pos) -> bool {
        let player = &state.players[me];
        state.players.iter().enumerate().any(|(j, o)| {
            j != me
                && o.pos != ahead
                && o.pos.step(o.facing) == ahead
                && (urgency(player.held), std::cmp::Reverse(me))
                    < (urgency(o.held), std::cmp::Reverse(j))
                && self.backoff.may_enter(state, me, j, ahead)
        })
    }

    /// The first move down the chosen distance field (N, S, E, W order on ties).
    fn descend(&self, map: &Map, from: Pos, blocked: bool, others: &[usize]) -> Action {
        let p = &map.planner;
        let dist = if blocked {
            &self.dist_blocked
        } else {
            &self.dist_free
        };
        let here = dist[p.cell_index(from).expect("floor")];
        for d in Direction::ALL {
            if let Some(nb) = p.cell_index(from.step(d)) {
                if dist[nb] != FAR && dist[nb] < here && !others.contains(&nb) {
                    return Action::from_direction(d);
                }
            }
        }
        Action::Stay
    }

    /// Moves to a free neighbouring cell, preferring cells with many floor neighbours (side pockets)
    /// and away from the blocking player.
    fn step_aside(&self, map: &Map, state: &State, me: usize, others: &[usize]) -> Action {
        let p = &map.planner;
        let pos = state.players[me].pos;
        let mut best: Option<(i32, Direction)> = None;
        for d in Direction::ALL {
            let q = pos.step(d);
            let Some(c) = p.cell_index(q) else { continue };
            if others.contains(&c) {
                continue;
            }
            let open = Direction::ALL
                .iter()
                .filter(|e| p.cell_index(q.step(**e)).is_some())
                .count() as i32;
            let score = open * 2 - map.crowding[c] as i32;
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, d));
            }
        }
        best.map_or(Action::Stay, |(_, d)| Action::from_direction(d))
    }

    /// A floor cell near `goal`'s cell (in `me`'s component) where standing is least in the way.
    pub fn parking(&mut self, map: &Map, state: &State, me: usize, near: Pos) -> Pos {
        let spot = self.parking_spot(map, state, me, near);
        let free = |c: Pos| {
            state
                .players
                .iter()
                .enumerate()
                .all(|(i, o)| i == me || o.pos != c)
        };
        match self.parked {
            // Keep the old spot while it is free and about as good (hysteresis).
            Some(old)
                if free(old)
                    && self.spot_score(map, old).is_some_and(|s| {
                        self.spot_score(map, spot).is_some_and(|n| s <= n + 2)
                    }) =>
            {
                old
            }
            _ => {
                self.parked = Some(spot);
                spot
            }
        }
    }

    /// The parking score of cell `c` against the last BFS (lower is better).
    fn spot_score(&self, map: &Map, c: Pos) -> Option<u32> {
        let i = map.planner.cell_index(c)?;
        let d = *self.dist_free.get(i)?;
        (d != FAR).then(|| parking_score(map, i, d))
    }

    fn parking_spot(&mut self, map: &Map, state: &State, me: usize, near: Pos) -> Pos {
        let p = &map.planner;
        let Some(tc) = p.cell_index(near) else {
            return state.players[me].pos;
        };
        self.bfs(map, tc, &[], false);
        let occupied = other_cells(map, state, me);
        let mut best: Option<(u32, usize)> = None;
        for (c, &d) in self.dist_free.iter().enumerate() {
            if d == FAR || occupied.contains(&c) {
                continue;
            }
            let score = parking_score(map, c, d);
            if best.is_none_or(|(b, _)| score < b) {
                best = Some((score, c));
            }
        }
        best.map_or(state.players[me].pos, |(_, c)| p.cells()[c])
    }
}
