//! Backing off when someone blocks the way, as a person would.
//!
//! A robot whose next move has been into another chef's cell on [`press_limit`] of the last
//! [`WINDOW`] steps (they stand where it wants to go and do not leave) stops pressing: it picks a
//! refuge, the nearest free cell off the other chef's way, walks there (other chefs are walls), and
//! waits until the other chef has moved on, or until a hold time runs out; then it replans. The
//! other chef's way is guessed as a person would: they are heading through the robot, so their lane
//! runs from the robot's cell straight on in their direction, following the corridor round bends,
//! up to the first junction. With no side cell (a ring of corridors) the robot retreats a few cells
//! back along the lane, and if they follow and press again it makes way afresh. If the same chef is
//! still standing in the same cell when the robot next has to back off, the hold time doubles (up
//! to [`HOLD_MAX`]), so a robot facing someone who never moves waits, retrying ever more rarely,
//! instead of shuttling back and forth; after two such back-offs [`BackOff::stubborn`] names them,
//! and the planners walk round them if there is any way ([`detour`] for `greedy`, an unlimited
//! detour slack for the task bots).
//!
//! A press is a step on which the agent's plan wants the cell another chef stands in, or (when the
//! agent tried to step into that same cell on the step before and did not get there) a cell another
//! chef next to it is facing: two chefs stepping into one cell both stay put. A chef merely standing
//! facing the cell is no press when we did not try to enter it (after an INTERACT, say, or while we
//! gave way): that once made the task bots back off from a partner waiting idle next to their path.
//!
//! Asymmetry, so that two robots never back off from each other forever: the player in seat 0
//! presses two steps longer before backing off than the others ([`press_limit`]). In the study the
//! person sits in seat 0, so the robot always yields first.
//!
//! **Invariant:** no robot deadlocks against a pressing human in a one-tile passage
//! (`crates/bots/tests/it/passage.rs`, `robots_get_past_a_pressing_human`), nor keeps pressing into or
//! shuttling in front of one who never moves (`robots_do_not_press_or_shuttle_against_a_stubborn_human`;
//! `reference_greedy_presses_against_a_stubborn_human` shows the criterion fails without back-off).
//!
//! Pure and deterministic: no randomness is drawn here, so it changes no RNG stream by itself.
//!
//! This file is the back-off's rules (when to back off, where to, how long to wait); `lane.rs`
//! guesses the other chef's way, and `search.rs` answers the distance questions the rules ask, on a
//! [`Terrain`] that the agents of one terrain share.

mod lane;
mod search;

pub use search::Terrain;

use kitchen::{Action, Direction, Kitchen, Pos, State, Tile};
use search::Bfs;
use std::sync::Arc;

/// No cell (in the search's neighbour table).
const NO_CELL: u16 = u16::MAX;

/// Steps of memory for counting presses.
pub const WINDOW: u32 = 8;
/// Steps waited at the refuge the first time.
pub const HOLD_MIN: u32 = 3;
/// The longest wait at the refuge.
pub const HOLD_MAX: u32 = 32;
/// How far (in steps) a refuge may be.
const REFUGE_RADIUS: u16 = 10;
/// How far back along the lane we retreat when there is no side cell.
const RETREAT: u16 = 3;
/// How many cells of the other chef's lane are guessed.
const LANE_LEN: usize = 12;

/// Presses within [`WINDOW`] steps after which player `me` backs off: 3, or 5 in seat 0.
pub fn press_limit(me: usize) -> usize {
    if me == 0 {
        5
    } else {
        3
    }
}

/// A back-off in progress.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Retreat {
    /// The chef we make way for.
    blocker: usize,
    /// Where they stood when we started backing off.
    blocker_from: Pos,
    /// Where we go.
    refuge: Pos,
    /// Timestep at which we give up waiting and replan.
    until: u32,
    /// Timestep we started.
    since: u32,
}

/// Back-off memory of one agent (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct BackOff {
    /// Timesteps on which we pressed, and into whom.
    presses: Vec<(u32, usize)>,
    retreat: Option<Retreat>,
    /// The last back-off: blocker, their cell, hold used (for doubling the hold).
    last: Option<(usize, Pos, u32)>,
    /// How many back-offs in a row were from the same chef standing in the same cell.
    repeats: u32,
    /// How many times we backed off this episode.
    count: u32,
    /// Our last move: timestep, from where, into which cell ([`BackOff::acted`]).
    tried: Option<(u32, Pos, Pos)>,
    /// Whether every step's chefs are recorded for [`BackOff::may_enter`] (off for agents that
    /// never ask it: [`BackOff::without_may_enter`]).
    skip_entries: bool,
    /// Every chef's cell and facing on the current step, and the step it was seen (`None`: not
    /// yet this episode).
    current: Vec<(Pos, Direction)>,
    current_at: Option<u32>,
    /// The same on the step before, if we saw that step (`before_seen`).
    before: Vec<(Pos, Direction)>,
    before_seen: bool,
    /// Reused breadth-first-search buffers (nothing is allocated per step).
    bfs: Bfs,
    /// Tests only: keep the full per-step bookkeeping (record every step, read the stalled cell
    /// at [`BackOff::active`], drop old presses on every [`BackOff::pressing`]), the reference the
    /// skipping is checked against.
    #[cfg(test)]
    eager: bool,
    #[cfg(test)]
    stalled_seen: Option<Pos>,
}

impl BackOff {
    /// Forgets the episode (keeping the buffers).
    pub fn reset(&mut self) {
        let BackOff {
            presses,
            retreat,
            last,
            repeats,
            count,
            tried,
            skip_entries: _,
            current,
            current_at,
            before,
            before_seen,
            bfs,
            #[cfg(test)]
                eager: _,
            #[cfg(test)]
            stalled_seen,
        } = self;
        #[cfg(test)]
        {
            *stalled_seen = None;
        }
        bfs.forget();
        presses.clear();
        *retreat = None;
        *last = None;
        *repeats = 0;
        *count = 0;
        *tried = None;
        current.clear();
        *current_at = None;
        before.clear();
        *before_seen = false;
    }

    /// A back-off memory for an agent that never calls [`BackOff::may_enter`]: it does not record
    /// every step's chefs (what only `may_enter` reads), so while nobody is in the way a step
    /// costs next to nothing. Everything else answers as [`BackOff::default`]'s does.
    pub fn without_may_enter() -> BackOff {
        BackOff {
            skip_entries: true,
            ..BackOff::default()
        }
    }

    /// This memory searching `terrain`, which other agents of the terrain may share (see
    /// [`Terrain`]); a kitchen of another terrain gets a terrain of its own.
    pub fn sharing(mut self, terrain: Arc<Terrain>) -> BackOff {
        self.bfs.search_on(terrain);
        self
    }

    /// The cell we tried to step into on the step before and did not get into (`tried` is set at
    /// the end of each step by [`BackOff::acted`], so this reads the previous step's move).
    #[inline]
    fn stalled_into(&self, state: &State, me: usize) -> Option<Pos> {
        #[cfg(test)]
        if self.eager {
            return self.stalled_seen;
        }
        self.stalled_from_tried(state, me)
    }

    /// [`BackOff::stalled_into`] worked out from `tried`.
    #[inline]
    fn stalled_from_tried(&self, state: &State, me: usize) -> Option<Pos> {
        let (t, from, cell) = self.tried?;
        (t + 1 == state.timestep && state.players.get(me).is_some_and(|p| p.pos == from))
            .then_some(cell)
    }

    /// How many times this agent has backed off since the last reset.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The chef who has made us back off at least twice from the same cell and still stands there
    /// (they are not going to move: a planner may look for a way round them).
    pub fn stubborn(&self, state: &State) -> Option<usize> {
        let (j, p, _) = self.last?;
        (self.repeats >= 2 && state.players.get(j)?.pos == p).then_some(j)
    }

    /// [`detour`] in this agent's reused search buffers.
    pub fn detour(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        to: Pos,
    ) -> Option<Action> {
        self.bfs.detour(kitchen, state, me, to)
    }

    /// Whether a back-off is in progress.
    pub fn is_active(&self) -> bool {
        self.retreat.is_some()
    }

    /// Call first thing each step: while backing off, the action to take (towards the refuge, or
    /// STAY there); `None` when the agent should act on its own.
    #[inline]
    pub fn active(&mut self, kitchen: &Kitchen, state: &State, me: usize) -> Option<Action> {
        #[cfg(test)]
        if self.eager {
            self.record(state);
            self.stalled_seen = self.stalled_from_tried(state, me);
        }
        if !self.skip_entries {
            self.record(state);
        }
        // Nothing else to do unless a back-off is in progress.
        self.retreat?;
        self.retreating(kitchen, state, me)
    }

    /// Records this step's chefs for [`BackOff::may_enter`] (once per timestep).
    fn record(&mut self, state: &State) {
        let now = state.timestep;
        if self.current_at != Some(now) {
            // The step before is what was current, if that was the previous timestep.
            std::mem::swap(&mut self.current, &mut self.before);
            self.before_seen = self.current_at.is_some_and(|t| t + 1 == now);
            self.current.clear();
            self.current
                .extend(state.players.iter().map(|p| (p.pos, p.facing)));
            self.current_at = Some(now);
        }
    }

    /// [`BackOff::active`] while a back-off is in progress.
    fn retreating(&mut self, kitchen: &Kitchen, state: &State, me: usize) -> Option<Action> {
        let now = state.timestep;
        let pos = state.players[me].pos;
        let r = self.retreat?;
        let Some(other) = state.players.get(r.blocker) else {
            self.retreat = None;
            return None;
        };
        let adjacent = manhattan(other.pos, pos) == 1;
        let moved = other.pos != r.blocker_from;
        if now >= r.until || (moved && !adjacent && now >= r.since + 2) {
            self.retreat = None;
            return None;
        }
        // They followed us and press into us again: make way afresh.
        if moved && adjacent && other.pos.step(other.facing) == pos {
            if let Some(refuge) = self.bfs.refuge(kitchen, state, me, r.blocker, other.pos) {
                let hold = r.until.saturating_sub(now).max(HOLD_MIN);
                self.retreat = Some(Retreat {
                    blocker_from: other.pos,
                    refuge,
                    until: now + self.bfs.distance(kitchen, state, me, refuge) as u32 + hold,
                    ..r
                });
                return Some(self.bfs.towards(kitchen, state, me, refuge));
            }
        }
        Some(self.bfs.towards(kitchen, state, me, r.refuge))
    }

    /// Call with the action the agent takes this step (after [`BackOff::active`] and any
    /// [`BackOff::pressing`]): a move that does not get anywhere is what makes a chef facing the
    /// same cell a press on the next step.
    #[inline]
    pub fn acted(&mut self, state: &State, me: usize, action: Action) {
        let pos = state.players[me].pos;
        self.tried = action
            .direction()
            .map(|d| (state.timestep, pos, pos.step(d)));
    }

    /// Whether chef `j`, next to `cell` and facing it, may be about to step into it. Not if they
    /// stood just so on the step before, while `cell` was free and we did not try to enter it:
    /// wanting it, they would have entered it (a chef waiting idle facing a passage is not
    /// contesting it). Always true for a [`BackOff::without_may_enter`] (it has not seen the step
    /// before).
    pub fn may_enter(&self, state: &State, me: usize, j: usize, cell: Pos) -> bool {
        let (true, Some(o)) = (self.before_seen, state.players.get(j)) else {
            return true;
        };
        let before = &self.before;
        let still = before.get(j) == Some(&(o.pos, o.facing));
        let was_free = before.iter().all(|(p, _)| *p != cell);
        !(still && was_free && self.stalled_into(state, me) != Some(cell))
    }

    /// Call when the agent's plan wants to step into `next` this step. If another chef stands
    /// there, that is a press; after [`press_limit`] presses within [`WINDOW`] steps into the same
    /// chef, the back-off starts and its first action is returned.
    #[inline]
    pub fn pressing(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        next: Pos,
    ) -> Option<Action> {
        #[cfg(test)]
        if self.eager {
            let now = state.timestep;
            self.presses.retain(|(t, _)| t + WINDOW > now);
        }
        // Someone stands in the cell, or (when we tried to step into it last step and did not get
        // there) stands next to it facing it: they are trying to step in too, and two chefs
        // entering one cell both stay put.
        let blocker = state
            .players
            .iter()
            .enumerate()
            .position(|(j, o)| j != me && o.pos == next)
            .or_else(|| {
                if self.stalled_into(state, me) != Some(next) {
                    return None;
                }
                state.players.iter().enumerate().position(|(j, o)| {
                    j != me && manhattan(o.pos, next) == 1 && o.pos.step(o.facing) == next
                })
            })?;
        self.pressed(kitchen, state, me, blocker, next)
    }

    /// [`BackOff::pressing`] once `blocker` presses: counts the press and backs off at the limit.
    /// Presses older than [`WINDOW`] are dropped here rather than on every step: nothing reads
    /// them in between, and the cut only grows with time, so the count is the same.
    fn pressed(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        blocker: usize,
        next: Pos,
    ) -> Option<Action> {
        let now = state.timestep;
        self.presses.retain(|(t, _)| t + WINDOW > now);
        if !self.presses.iter().any(|(t, _)| *t == now) {
            self.presses.push((now, blocker));
        }
        let n = self.presses.iter().filter(|(_, j)| *j == blocker).count();
        if n < press_limit(me) {
            return None;
        }
        let refuge = self.bfs.refuge(kitchen, state, me, blocker, next)?;
        let from = state.players[blocker].pos;
        let (hold, repeats) = match self.last {
            Some((j, p, h)) if j == blocker && p == from => {
                ((h * 2).min(HOLD_MAX), self.repeats + 1)
            }
            _ => (HOLD_MIN, 1),
        };
        self.last = Some((blocker, from, hold));
        self.repeats = repeats;
        self.presses.clear();
        self.count += 1;
        self.retreat = Some(Retreat {
            blocker,
            blocker_from: from,
            refuge,
            until: now + self.bfs.distance(kitchen, state, me, refuge) as u32 + hold,
            since: now,
        });
        Some(self.bfs.towards(kitchen, state, me, refuge))
    }
}

/// Whether a chef other than `me` stands on `p`.
fn held_by_another(state: &State, me: usize, p: Pos) -> bool {
    state
        .players
        .iter()
        .enumerate()
        .any(|(j, o)| j != me && o.pos == p)
}

fn manhattan(a: Pos, b: Pos) -> u32 {
    (a.x.abs_diff(b.x) + a.y.abs_diff(b.y)) as u32
}

fn floor(kitchen: &Kitchen, p: Pos) -> bool {
    (p.x as usize) < kitchen.width()
        && (p.y as usize) < kitchen.height()
        && kitchen.tile(p) == Tile::Floor
}

/// One step towards floor cell `to` with the other players as walls and no distance limit, or
/// `None` if they wall it off (a way round someone who does not move). Allocates its search
/// buffers; [`BackOff::detour`] reuses an agent's.
pub fn detour(kitchen: &Kitchen, state: &State, me: usize, to: Pos) -> Option<Action> {
    Bfs::default().detour(kitchen, state, me, to)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Agent, AgentRng, Greedy, GreedyOptions, RandomAgent};
    use kitchen::StepInfo;
    use rand::{Rng, SeedableRng};

    pub(super) fn kitchens() -> Vec<Kitchen> {
        layouts::builtin_names()
            .into_iter()
            .map(|n| Kitchen::new(layouts::parse_builtin(n).unwrap().unwrap()).unwrap())
            .collect()
    }

    impl BackOff {
        /// The full per-step bookkeeping (see the `eager` field).
        fn eager() -> BackOff {
            BackOff {
                eager: true,
                ..BackOff::default()
            }
        }
    }

    /// The players of seed `seed`'s game: greedies, but a random partner in seat 1 for seed 2.
    pub(super) fn greedies_or_a_random_partner(
        kitchen: &Kitchen,
        seed: u64,
    ) -> Vec<Box<dyn Agent>> {
        (0..kitchen.num_players())
            .map(|i| -> Box<dyn Agent> {
                if seed == 2 && i == 1 {
                    Box::new(RandomAgent::new(false))
                } else {
                    Box::new(Greedy::new(kitchen, GreedyOptions::default()))
                }
            })
            .collect()
    }

    /// The skipping back-offs (`default`, which still records for `may_enter`, and
    /// `without_may_enter`) answer every call as the one doing the full per-step bookkeeping, over
    /// real games (greedy pairs press a lot on the small kitchens) with extra probes: presses into
    /// every side and `may_enter` for every chef and side.
    #[test]
    fn skipping_the_bookkeeping_changes_no_answer() {
        let mut presses = 0;
        let mut backoffs = 0;
        for kitchen in kitchens() {
            for seed in 0..6u64 {
                let mut agents: Vec<Box<dyn Agent>> = (0..kitchen.num_players())
                    .map(|i| -> Box<dyn Agent> {
                        if seed % 3 == 2 && i == 1 {
                            Box::new(RandomAgent::new(false))
                        } else {
                            let opts = GreedyOptions {
                                backoff: seed % 2 == 0,
                                ..GreedyOptions::default()
                            };
                            Box::new(Greedy::new(&kitchen, opts))
                        }
                    })
                    .collect();
                let n = agents.len();
                let mut eager: Vec<BackOff> = (0..n).map(|_| BackOff::eager()).collect();
                let mut full: Vec<BackOff> = (0..n).map(|_| BackOff::default()).collect();
                let mut quiet: Vec<BackOff> =
                    (0..n).map(|_| BackOff::without_may_enter()).collect();
                let mut rng = AgentRng::seed_from_u64(seed);
                let mut probe = AgentRng::seed_from_u64(seed + 100);
                let mut state = kitchen.start_state();
                let mut info = StepInfo::default();
                let mut joint = vec![Action::Stay; n];
                for _ in 0..300 {
                    for (i, a) in agents.iter_mut().enumerate() {
                        joint[i] = a.act(&kitchen, &state, i, &mut rng);
                    }
                    for me in 0..n {
                        let e = eager[me].active(&kitchen, &state, me);
                        assert_eq!(full[me].active(&kitchen, &state, me), e);
                        assert_eq!(quiet[me].active(&kitchen, &state, me), e);
                        let pos = state.players[me].pos;
                        for j in 0..n {
                            for d in Direction::ALL {
                                assert_eq!(
                                    full[me].may_enter(&state, me, j, pos.step(d)),
                                    eager[me].may_enter(&state, me, j, pos.step(d)),
                                );
                            }
                        }
                        let mut took = e;
                        if took.is_none() {
                            // Where the agent goes, then (sometimes) a random side.
                            let mut wants: Vec<Pos> = joint[me]
                                .direction()
                                .map(|d| pos.step(d))
                                .into_iter()
                                .collect();
                            if probe.gen_bool(0.5) {
                                wants.push(pos.step(Direction::ALL[probe.gen_range(0..4)]));
                            }
                            for next in wants {
                                presses += state.players.iter().any(|o| o.pos == next) as u32;
                                let e = eager[me].pressing(&kitchen, &state, me, next);
                                assert_eq!(full[me].pressing(&kitchen, &state, me, next), e);
                                assert_eq!(quiet[me].pressing(&kitchen, &state, me, next), e);
                                if e.is_some() {
                                    took = e;
                                    break;
                                }
                            }
                        }
                        let a = took.unwrap_or(joint[me]);
                        for b in [&mut eager[me], &mut full[me], &mut quiet[me]] {
                            b.acted(&state, me, a);
                        }
                        assert_eq!(full[me].count(), eager[me].count());
                        assert_eq!(quiet[me].count(), eager[me].count());
                        assert_eq!(quiet[me].is_active(), eager[me].is_active());
                        assert_eq!(quiet[me].stubborn(&state), eager[me].stubborn(&state));
                    }
                    kitchen.step(&mut state, &joint, &mut info);
                }
                backoffs += eager.iter().map(|b| b.count()).sum::<u32>();
            }
        }
        // The games did press and back off, so the slow paths were compared too.
        assert!(presses > 1000, "{presses} presses");
        assert!(backoffs > 100, "{backoffs} back-offs");
    }
}
