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

use kitchen::{Action, Direction, Kitchen, Pos, State, Tile};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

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
        self.bfs.terrain = Some(terrain);
        self.bfs.current = None;
        self.bfs.field_of = None;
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

/// Whether two terrains are equal: `a == b`, compared without branching per tile (this runs on
/// every search).
#[inline]
fn same_tiles(a: &[Tile], b: &[Tile]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .fold(0u8, |differ, (x, y)| differ | (*x as u8 ^ *y as u8))
            == 0
}

/// Up to [`LANE_LEN`] cells in order, kept on the stack (a lane is guessed on every back-off).
#[derive(Copy, Clone, Debug)]
struct Lane {
    cells: [Pos; LANE_LEN],
    len: usize,
}

impl Lane {
    fn of(first: &[Pos]) -> Lane {
        let mut lane = Lane {
            cells: [Pos::new(0, 0); LANE_LEN],
            len: 0,
        };
        for p in first {
            lane.push(*p);
        }
        lane
    }

    fn len(&self) -> usize {
        self.len
    }

    fn push(&mut self, p: Pos) {
        self.cells[self.len] = p;
        self.len += 1;
    }

    fn contains(&self, p: &Pos) -> bool {
        self.cells[..self.len].contains(p)
    }

    fn iter(&self) -> std::slice::Iter<'_, Pos> {
        self.cells[..self.len].iter()
    }
}

/// The other chef's lane: from the cell `from` next to ours through our cell on in their direction
/// of travel, round bends of the corridor, up to and including the first junction.
fn lane(kitchen: &Kitchen, from: Pos, mine: Pos) -> Lane {
    lane_on(|p| floor(kitchen, p), from, mine)
}

/// [`lane`] with `floor` telling floor cells (what [`floor`] answers).
#[inline]
fn lane_on(floor: impl Fn(Pos) -> bool, from: Pos, mine: Pos) -> Lane {
    let Some(mut d) = Direction::ALL.into_iter().find(|d| from.step(*d) == mine) else {
        return Lane::of(&[mine]);
    };
    let (mut prev, mut cur) = (from, mine);
    let mut out = Lane::of(&[from, cur]);
    while out.len() < LANE_LEN {
        let ahead = cur.step(d);
        let mut exits = Direction::ALL.into_iter().filter(|e| {
            let q = cur.step(*e);
            q != prev && floor(q)
        });
        let (first, more) = (exits.next(), exits.next().is_some());
        // With one exit the lane follows it: straight on if it can, else round the bend.
        let next = if let (Some(e), false) = (first, more) {
            e
        } else {
            // A junction: the lane goes on straight if it can, and we stop guessing.
            if floor(ahead) {
                out.push(ahead);
            }
            break;
        };
        d = next;
        prev = cur;
        cur = cur.step(d);
        if out.contains(&cur) {
            break;
        }
        out.push(cur);
    }
    out
}

/// What the back-off's searches know of one terrain, built once and shared by every agent of
/// that terrain ([`BackOff::sharing`]; greedy's [`crate::GreedyShared`] holds one): each cell's
/// floor neighbours, the bit masks of a small grid, and the fields searched so far.
///
/// A field (distances from a cell, the other chef as a wall) depends on nothing but the terrain
/// and what it was searched from, so one agent's search serves every agent of the terrain; each
/// kept field is written once ([`OnceLock`]) and never changes, so agents on other threads read
/// it whole or not at all.
#[derive(Debug)]
pub struct Terrain {
    tiles: Vec<Tile>,
    width: usize,
    /// Every cell's floor neighbours in N, S, E, W order (`NO_CELL` where there is none).
    neighbours: Vec<[u16; 4]>,
    /// For grids of at most 128 cells (every shipped kitchen), the search runs on bit sets: bit i
    /// is cell i (row-major). The floor cells, and the cells not in the last (first) column.
    small: Option<SmallGrid>,
    /// On a small grid, the fields searched with exactly one other chef (see [`KeptFields`]).
    kept: Option<KeptFields>,
}

impl Terrain {
    /// What the searches know of `kitchen`'s terrain (no field searched yet).
    pub fn new(kitchen: &Kitchen) -> Terrain {
        let layout = kitchen.layout();
        let (w, h) = (kitchen.width(), kitchen.height());
        let mut neighbours = Vec::with_capacity(w * h);
        for i in 0..w * h {
            let c = Pos::new((i % w) as u8, (i / w) as u8);
            let mut row = [NO_CELL; 4];
            for (k, dir) in Direction::ALL.into_iter().enumerate() {
                let q = c.step(dir);
                if floor(kitchen, q) {
                    row[k] = (q.y as usize * w + q.x as usize) as u16;
                }
            }
            neighbours.push(row);
        }
        let small = (w * h <= 128 && w < 128).then(|| {
            let mut g = SmallGrid {
                floor: 0,
                not_last_col: 0,
                not_first_col: 0,
            };
            for i in 0..w * h {
                let c = Pos::new((i % w) as u8, (i / w) as u8);
                if floor(kitchen, c) {
                    g.floor |= 1 << i;
                }
                if i % w != w - 1 {
                    g.not_last_col |= 1 << i;
                }
                if i % w != 0 {
                    g.not_first_col |= 1 << i;
                }
            }
            g
        });
        let kept = small.map(|g| KeptFields::new(g.floor, w * h));
        Terrain {
            tiles: layout.tiles.clone(),
            width: layout.width,
            neighbours,
            small,
            kept,
        }
    }

    /// Whether this is `kitchen`'s terrain.
    #[inline]
    fn is_of(&self, kitchen: &Kitchen) -> bool {
        let layout = kitchen.layout();
        self.width == layout.width && same_tiles(&self.tiles, &layout.tiles)
    }
}

/// Fields searched on a small grid with exactly one other chef (every 2-player game on a shipped
/// kitchen), kept by (radius class, from cell, wall cell), both cells floor: the search depends on
/// nothing else once the terrain is fixed, and the chefs of a terrain visit few such triples, so
/// most searches become a lookup.
#[derive(Debug)]
struct KeptFields {
    /// Each grid cell's index among the floor cells (`NO_CELL` off the floor).
    floor_index: Vec<u16>,
    floor_cells: usize,
    /// Field by `(class * floor_cells + from) * floor_cells + wall` (floor indices).
    slots: Box<[OnceLock<Box<Field>>]>,
    /// How many slots are set (at most `cap`, [`KEPT_FIELDS`] but in tests).
    count: AtomicUsize,
    cap: usize,
}

/// A kept field: distances by cell and the layers of the bit-set search (see [`Bfs`]).
#[derive(Debug)]
struct Field {
    dist: Box<[u16]>,
    layers: Box<[u128]>,
}

/// How many fields a terrain keeps at most ([`KeptFields`]): a partner who wanders (a random or
/// learning one) visits every (from, wall) pair in time; this bounds the memory they take.
const KEPT_FIELDS: usize = 4096;

impl KeptFields {
    fn new(floor: u128, cells: usize) -> KeptFields {
        let mut floor_index = vec![NO_CELL; cells];
        let mut n = 0;
        for (i, f) in floor_index.iter_mut().enumerate() {
            if floor >> i & 1 != 0 {
                *f = n;
                n += 1;
            }
        }
        let n = n as usize;
        KeptFields {
            floor_index,
            floor_cells: n,
            slots: (0..2 * n * n).map(|_| OnceLock::new()).collect(),
            count: AtomicUsize::new(0),
            cap: KEPT_FIELDS,
        }
    }

    /// The slot for (`class`, `from`, `wall`), grid cells; `None` if either is off the floor.
    #[inline]
    fn slot(&self, class: usize, from: usize, wall: usize) -> Option<usize> {
        let (f, w) = (self.floor_index[from], self.floor_index[wall]);
        if f == NO_CELL || w == NO_CELL {
            return None;
        }
        let n = self.floor_cells;
        Some((class * n + f as usize) * n + w as usize)
    }
}

/// Breadth-first-search buffers kept between steps: distances by cell (row-major) and the queue.
/// The last field is kept with what it was computed from, so asking again for the same field (the
/// distance to a refuge and the first step there, or each step of a walk while the others stand
/// still) does not search again.
#[derive(Clone, Debug, Default)]
struct Bfs {
    dist: Vec<u16>,
    /// On a small grid, the same field by layers: `layers[k]` holds the cells at distance k + 1
    /// (bit i is cell i), as [`Bfs::search_bits`] finds them.
    layers: Vec<u128>,
    queue: Vec<u16>,
    /// What `dist` holds: the field from this cell within this radius, for this seat, on a grid of
    /// this width and height, with the other chefs (walls) at `walls`.
    field_of: Option<(Pos, u16, usize, usize, usize)>,
    walls: Vec<Pos>,
    /// `walls`' cell indices (those on the grid).
    wall_cells: Vec<u16>,
    /// The terrain searched (built on the first search, or handed in by [`BackOff::sharing`];
    /// built afresh if asked about another grid).
    terrain: Option<Arc<Terrain>>,
    /// Tests only: find refuges by scanning `dist` even on a small grid (the reference the
    /// search by layers is checked against).
    #[cfg(test)]
    refuge_by_scan: bool,
    /// `Some(slot)` while the current field is the terrain's kept field in `slot` (then `dist`
    /// and `layers` are not it).
    current: Option<usize>,
    /// Tests only: never keep fields (search every time), and how many fields were read back.
    #[cfg(test)]
    keep_none: bool,
    #[cfg(test)]
    kept_reads: u64,
}

/// A grid of at most 128 cells as bit masks (see [`Terrain`]'s `small`).
#[derive(Copy, Clone, Debug)]
struct SmallGrid {
    floor: u128,
    not_last_col: u128,
    not_first_col: u128,
}

impl Bfs {
    /// Forgets the kept field (a new episode).
    fn forget(&mut self) {
        self.field_of = None;
    }

    /// Makes `terrain` describe `kitchen`'s grid.
    #[inline]
    fn know(&mut self, kitchen: &Kitchen) {
        if self.terrain.as_ref().is_some_and(|t| t.is_of(kitchen)) {
            return;
        }
        self.terrain = Some(Arc::new(Terrain::new(kitchen)));
        self.field_of = None;
        self.current = None;
    }

    /// The terrain (after [`Bfs::know`]).
    #[inline]
    fn terrain(&self) -> &Terrain {
        self.terrain.as_ref().expect("know() first")
    }

    /// The small grid's bit masks, if the grid is small (after [`Bfs::know`]).
    #[inline]
    fn small(&self) -> Option<SmallGrid> {
        self.terrain.as_ref().and_then(|t| t.small)
    }

    /// Floor distances from `from`, other players as walls, within [`REFUGE_RADIUS`] (cells
    /// further or unreachable are `u16::MAX`), in `self.dist`.
    fn field(&mut self, kitchen: &Kitchen, state: &State, me: usize, from: Pos) {
        self.field_within(kitchen, state, me, from, REFUGE_RADIUS);
    }

    /// [`Bfs::field`] within `radius` steps (`u16::MAX`: no limit).
    fn field_within(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        from: Pos,
        radius: u16,
    ) {
        self.know(kitchen);
        let w = kitchen.width();
        let key = (from, radius, me, w, kitchen.height());
        let others = state
            .players
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != me)
            .map(|(_, o)| o.pos);
        if self.kept_field(kitchen, state, me, from, radius) {
            return;
        }
        self.current = None;
        if self.field_of == Some(key) && self.walls.iter().copied().eq(others.clone()) {
            return;
        }
        self.field_of = Some(key);
        self.walls.clear();
        self.walls.extend(others);
        let h = kitchen.height();
        self.wall_cells.clear();
        self.wall_cells.extend(
            self.walls
                .iter()
                .filter(|p| (p.x as usize) < w && (p.y as usize) < h)
                .map(|p| (p.y as usize * w + p.x as usize) as u16),
        );
        let start = (from.y as usize * w + from.x as usize) as u16;
        match self.small() {
            Some(g) => self.search_bits(g, w, h, start, radius),
            None => self.search_queue(w, h, start, radius),
        }
    }

    /// [`Bfs::field_within`] read from (or searched into) the terrain's kept fields, when they
    /// apply: a small grid, exactly one other chef, `from` and their cell floor, and the radius
    /// [`REFUGE_RADIUS`] or unlimited. Returns whether they applied (`current` is then the field).
    fn kept_field(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        from: Pos,
        radius: u16,
    ) -> bool {
        #[cfg(test)]
        if self.keep_none {
            return false;
        }
        let (w, h) = (kitchen.width(), kitchen.height());
        let Some(terrain) = &self.terrain else {
            return false;
        };
        let (Some(g), Some(k), 2) = (terrain.small, &terrain.kept, state.players.len()) else {
            return false;
        };
        if me > 1 {
            return false;
        }
        let wall = state.players[1 - me].pos;
        let class = match radius {
            REFUGE_RADIUS => 0,
            u16::MAX => 1,
            _ => return false,
        };
        let on_grid = |p: Pos| (p.x as usize) < w && (p.y as usize) < h;
        if !on_grid(wall) || !on_grid(from) {
            return false;
        }
        let (start, wall_cell) = (
            from.y as usize * w + from.x as usize,
            wall.y as usize * w + wall.x as usize,
        );
        let Some(slot) = k.slot(class, start, wall_cell) else {
            return false;
        };
        if k.slots[slot].get().is_some() {
            #[cfg(test)]
            {
                self.kept_reads += 1;
            }
            self.current = Some(slot);
            return true;
        }
        if k.count.load(Ordering::Relaxed) >= k.cap {
            // Full: search as without keeping.
            return false;
        }
        // Search once, into the plain buffers, and keep the result.
        self.wall_cells.clear();
        self.wall_cells.push(wall_cell as u16);
        self.search_bits(g, w, h, start as u16, radius);
        // The plain buffers no longer hold what `field_of` names.
        self.field_of = None;
        let field = Field {
            dist: self.dist.as_slice().into(),
            layers: self.layers.as_slice().into(),
        };
        let k = self.terrain().kept.as_ref().expect("kept fields");
        // Another agent may have kept the same field meanwhile: it is this one.
        if k.slots[slot].set(Box::new(field)).is_ok() {
            k.count.fetch_add(1, Ordering::Relaxed);
        }
        self.current = Some(slot);
        true
    }

    /// The kept field in `slot` (set: `current` names only set slots).
    #[inline]
    fn kept(&self, slot: usize) -> &Field {
        let kept = self.terrain().kept.as_ref().expect("kept fields");
        kept.slots[slot].get().expect("a set slot")
    }

    /// [`lane`], reading floor from the small grid's bits when there is one (after
    /// [`Bfs::know`]).
    #[inline]
    fn lane(&self, kitchen: &Kitchen, from: Pos, mine: Pos) -> Lane {
        #[cfg(test)]
        if self.refuge_by_scan {
            return lane(kitchen, from, mine);
        }
        match self.small() {
            Some(g) => {
                let (w, h) = (kitchen.width(), kitchen.height());
                lane_on(
                    |p| {
                        (p.x as usize) < w
                            && (p.y as usize) < h
                            && g.floor >> (p.y as usize * w + p.x as usize) & 1 != 0
                    },
                    from,
                    mine,
                )
            }
            None => lane(kitchen, from, mine),
        }
    }

    /// The current field's distances by cell (row-major).
    #[inline]
    fn d(&self) -> &[u16] {
        match self.current {
            Some(slot) => &self.kept(slot).dist,
            None => &self.dist,
        }
    }

    /// The current field's layers (see `layers`; small grids only).
    #[inline]
    fn layer_bits(&self) -> &[u128] {
        match self.current {
            Some(slot) => &self.kept(slot).layers,
            None => &self.layers,
        }
    }
    /// The search of [`Bfs::field_within`] from cell index `start` with `wall_cells` as walls, on
    /// bit sets (a grid of at most 128 cells): the same distances as [`Bfs::search_queue`].
    fn search_bits(&mut self, g: SmallGrid, w: usize, h: usize, start: u16, radius: u16) {
        let (d, walls, layers) = (&mut self.dist, &self.wall_cells, &mut self.layers);
        d.clear();
        d.resize(w * h, u16::MAX);
        d[start as usize] = 0;
        layers.clear();
        // One layer of the search per round: the frontier's floor neighbours not yet seen
        // and not walled by a chef, all at the next distance.
        let mut wall = 0u128;
        for &c in walls {
            wall |= 1 << c;
        }
        let open = g.floor & !wall;
        let mut seen = 1u128 << start;
        let mut frontier = seen;
        let mut depth = 0u16;
        while frontier != 0 && depth < radius {
            let f = frontier;
            let spread =
                (f >> w) | (f << w) | ((f & g.not_last_col) << 1) | ((f & g.not_first_col) >> 1);
            frontier = spread & open & !seen;
            seen |= frontier;
            depth += 1;
            if frontier != 0 {
                layers.push(frontier);
            }
            let mut m = frontier;
            while m != 0 {
                d[m.trailing_zeros() as usize] = depth;
                m &= m - 1;
            }
        }
    }

    /// The search of [`Bfs::field_within`] from cell index `start` with `wall_cells` as walls, with
    /// a queue over the neighbour table (any grid).
    fn search_queue(&mut self, w: usize, h: usize, start: u16, radius: u16) {
        let neighbours = &self.terrain.as_ref().expect("know() first").neighbours;
        let (d, walls) = (&mut self.dist, &self.wall_cells);
        d.clear();
        d.resize(w * h, u16::MAX);
        // A queue read from the front by index: the order of a `VecDeque`, without reallocating.
        // Floor cells with another chef on them are walls.
        let queue = &mut self.queue;
        queue.clear();
        queue.push(start);
        d[start as usize] = 0;
        let mut head = 0;
        while let Some(&c) = queue.get(head) {
            head += 1;
            let dc = d[c as usize];
            if dc >= radius {
                continue;
            }
            for q in neighbours[c as usize] {
                if q != NO_CELL && d[q as usize] == u16::MAX && !walls.contains(&q) {
                    d[q as usize] = dc + 1;
                    queue.push(q);
                }
            }
        }
    }

    /// Steps from our cell to `to` (other players as walls; 0 if unreachable).
    fn distance(&mut self, kitchen: &Kitchen, state: &State, me: usize, to: Pos) -> u16 {
        self.field(kitchen, state, me, to);
        let pos = state.players[me].pos;
        let d = self.d()[pos.y as usize * kitchen.width() + pos.x as usize];
        if d == u16::MAX {
            0
        } else {
            d
        }
    }

    /// The nearest free cell off `blocker`'s lane and not next to them that we can reach without
    /// passing them (row-major order on ties); `None` if there is none within reach. `entry` is
    /// the cell next to ours they come from (their own, or the one we both try to enter).
    fn refuge(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        blocker: usize,
        entry: Pos,
    ) -> Option<Pos> {
        let pos = state.players[me].pos;
        self.know(kitchen);
        let lane = self.lane(kitchen, entry, pos);
        self.field(kitchen, state, me, pos);
        let d = self.d();
        let w = kitchen.width();
        let h = kitchen.height();
        let mut best: Option<(u16, Pos)> = None;
        #[cfg(test)]
        let by_layers = self.small().is_some() && !self.refuge_by_scan;
        #[cfg(not(test))]
        let by_layers = self.small().is_some();
        if by_layers {
            // The nearest layer with a cell off the lane and not next to the blocker; its lowest
            // bit is the first such cell in row-major order (the scan below, on bit sets).
            let bit = |p: Pos| {
                if (p.x as usize) < w && (p.y as usize) < h {
                    1u128 << (p.y as usize * w + p.x as usize)
                } else {
                    0
                }
            };
            let b = state.players[blocker].pos;
            let mut banned = lane.iter().fold(0u128, |m, p| m | bit(*p)) | bit(b);
            // Cells at Manhattan distance 1 (with coordinates on the grid).
            if b.x > 0 {
                banned |= bit(Pos::new(b.x - 1, b.y));
            }
            if b.y > 0 {
                banned |= bit(Pos::new(b.x, b.y - 1));
            }
            if b.x < u8::MAX {
                banned |= bit(Pos::new(b.x + 1, b.y));
            }
            if b.y < u8::MAX {
                banned |= bit(Pos::new(b.x, b.y + 1));
            }
            for (k, layer) in self.layer_bits().iter().enumerate() {
                let m = layer & !banned;
                if m != 0 {
                    let i = m.trailing_zeros() as usize;
                    best = Some(((k + 1) as u16, Pos::new((i % w) as u8, (i / w) as u8)));
                    break;
                }
            }
        } else {
            Self::scan_refuge(d, w, h, &lane, state.players[blocker].pos, &mut best);
        }
        if best.is_none() {
            // No side cell: retreat along the lane, a few cells (a person backs out of a
            // corridor), or wait where we are at a dead end.
            let idx = |p: Pos| p.y as usize * w + p.x as usize;
            best = lane
                .iter()
                .filter(|p| d[idx(**p)] != u16::MAX && d[idx(**p)] <= RETREAT)
                .max_by_key(|p| d[idx(**p)])
                .map(|p| (d[idx(*p)], *p));
        }
        best.map(|(_, p)| p)
    }

    /// [`Bfs::refuge`]'s search for a side cell by scanning the field `d` cell by cell.
    fn scan_refuge(
        d: &[u16],
        w: usize,
        h: usize,
        lane: &Lane,
        blocker: Pos,
        best: &mut Option<(u16, Pos)>,
    ) {
        for y in 0..h {
            for x in 0..w {
                let c = d[y * w + x];
                let p = Pos::new(x as u8, y as u8);
                if c == u16::MAX || c == 0 || lane.contains(&p) {
                    continue;
                }
                // Not next to the blocker either: we would be in their way as they pass.
                if manhattan(p, blocker) <= 1 {
                    continue;
                }
                if best.is_none_or(|(b, _)| c < b) {
                    *best = Some((c, p));
                }
            }
        }
    }

    /// See [`detour`]: the same search (first-in first-out, no distance limit) in these buffers.
    fn detour(&mut self, kitchen: &Kitchen, state: &State, me: usize, to: Pos) -> Option<Action> {
        let pos = state.players[me].pos;
        if pos == to {
            return Some(Action::Stay);
        }
        if held_by_another(state, me, to) {
            return None;
        }
        self.field_within(kitchen, state, me, to, u16::MAX);
        let w = kitchen.width();
        let d = self.d();
        let idx = |p: Pos| p.y as usize * w + p.x as usize;
        let here = d[idx(pos)];
        if here == u16::MAX {
            return None;
        }
        Direction::ALL
            .into_iter()
            .find(|dir| {
                let q = pos.step(*dir);
                floor(kitchen, q) && d[idx(q)] < here
            })
            .map(Action::from_direction)
    }

    /// One step towards `to` (other players as walls), STAY if there or unreachable.
    fn towards(&mut self, kitchen: &Kitchen, state: &State, me: usize, to: Pos) -> Action {
        let pos = state.players[me].pos;
        if pos == to {
            return Action::Stay;
        }
        self.field(kitchen, state, me, to);
        let d = self.d();
        let w = kitchen.width();
        let here = d[pos.y as usize * w + pos.x as usize];
        for dir in Direction::ALL {
            let q = pos.step(dir);
            if floor(kitchen, q) {
                let v = d[q.y as usize * w + q.x as usize];
                if v != u16::MAX && v < here {
                    return Action::from_direction(dir);
                }
            }
        }
        Action::Stay
    }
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

    fn kitchens() -> Vec<Kitchen> {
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
    fn greedies_or_a_random_partner(kitchen: &Kitchen, seed: u64) -> Vec<Box<dyn Agent>> {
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

    /// A field read back from the kept fields is the one a fresh search finds: distances and
    /// layers, over real games (greedy pairs, a random partner) on every shipped kitchen, from
    /// random cells with the radii the back-off uses and one it does not (so kept and plain
    /// fields take turns, as do searches for either seat). Two searchers share one terrain (one
    /// reads what the other kept), and on one of the kitchens' terrains the cap is low enough to
    /// fill, so searches past it are compared too.
    #[test]
    fn kept_fields_are_the_fields_searched_afresh() {
        let (mut reads, mut full) = (0u64, 0);
        for (i, kitchen) in kitchens().into_iter().enumerate() {
            let (w, h) = (kitchen.width(), kitchen.height());
            let mut terrain = Terrain::new(&kitchen);
            let cap = if i % 2 == 0 { 32 } else { KEPT_FIELDS };
            terrain.kept.as_mut().expect("a small grid").cap = cap;
            let terrain = Arc::new(terrain);
            let sharing = || Bfs {
                terrain: Some(Arc::clone(&terrain)),
                ..Bfs::default()
            };
            let mut kept = [sharing(), sharing()];
            for seed in 0..3u64 {
                let n = kitchen.num_players();
                let mut agents = greedies_or_a_random_partner(&kitchen, seed);
                let mut fresh = Bfs {
                    keep_none: true,
                    ..Bfs::default()
                };
                let mut rng = AgentRng::seed_from_u64(seed);
                let mut probe = AgentRng::seed_from_u64(seed + 50);
                let mut state = kitchen.start_state();
                let mut info = StepInfo::default();
                let mut joint = vec![Action::Stay; n];
                for t in 0..300 {
                    for _ in 0..8 {
                        let me = probe.gen_range(0..n);
                        let from = if probe.gen_bool(0.5) {
                            state.players[probe.gen_range(0..n)].pos
                        } else {
                            Pos::new(probe.gen_range(0..w) as u8, probe.gen_range(0..h) as u8)
                        };
                        let radius = [REFUGE_RADIUS, u16::MAX, 3][probe.gen_range(0..3)];
                        let kept = &mut kept[probe.gen_range(0..2)];
                        kept.field_within(&kitchen, &state, me, from, radius);
                        fresh.field_within(&kitchen, &state, me, from, radius);
                        assert_eq!(kept.d(), fresh.d(), "step {t} seat {me} from {from:?}");
                        if kept.small().is_some() {
                            assert_eq!(kept.layer_bits(), fresh.layer_bits(), "step {t}");
                        }
                    }
                    for (i, a) in agents.iter_mut().enumerate() {
                        joint[i] = a.act(&kitchen, &state, i, &mut rng);
                    }
                    kitchen.step(&mut state, &joint, &mut info);
                }
                assert_eq!(fresh.kept_reads, 0);
            }
            let k = terrain.kept.as_ref().expect("a small grid");
            let count = k.count.load(Ordering::Relaxed);
            assert_eq!(count, k.slots.iter().filter(|s| s.get().is_some()).count());
            assert!(count <= cap, "at most {cap} kept");
            full += usize::from(count == cap);
            reads += kept.iter().map(|b| b.kept_reads).sum::<u64>();
        }
        // Searches past the cap (a full terrain searches as without keeping) were compared too.
        assert!(full > 0, "no terrain filled its kept fields");
        assert!(reads > 5_000, "kept fields were read {reads} times");
    }

    /// `same_tiles` is slice equality: every shipped kitchen's terrain against itself, against
    /// every other, and with each single cell changed to each other tile.
    #[test]
    fn same_tiles_is_terrain_equality() {
        let all = [
            Tile::Floor,
            Tile::Counter,
            Tile::OnionDispenser,
            Tile::TomatoDispenser,
            Tile::DishDispenser,
            Tile::Pot,
            Tile::Serving,
        ];
        let ks = kitchens();
        for a in &ks {
            for b in &ks {
                let (x, y) = (&a.layout().tiles, &b.layout().tiles);
                assert_eq!(same_tiles(x, y), x == y);
            }
            let mut t = a.layout().tiles.clone();
            assert!(same_tiles(&t, &a.layout().tiles));
            assert!(!same_tiles(&t[1..], &a.layout().tiles));
            for i in 0..t.len() {
                let keep = t[i];
                for other in all {
                    t[i] = other;
                    assert_eq!(same_tiles(&t, &a.layout().tiles), other == keep);
                }
                t[i] = keep;
            }
        }
    }

    /// The refuge found by layers of the bit-set search (and the lane read from the grid's bits)
    /// is the one the cell-by-cell scan of the
    /// field finds, for every chef, every other chef as the blocker and every entry cell around
    /// them, on every step of real games (greedy pairs and a random partner) on every shipped
    /// kitchen, with searches made in between (so a kept field is reused as in play).
    #[test]
    fn refuges_by_layers_match_the_scan() {
        let (mut found, mut none) = (0u64, 0u64);
        for kitchen in kitchens() {
            for seed in 0..3u64 {
                let n = kitchen.num_players();
                let mut agents = greedies_or_a_random_partner(&kitchen, seed);
                let mut layers = Bfs::default();
                let mut scan = Bfs {
                    refuge_by_scan: true,
                    ..Bfs::default()
                };
                let mut rng = AgentRng::seed_from_u64(seed);
                let mut state = kitchen.start_state();
                let mut info = StepInfo::default();
                let mut joint = vec![Action::Stay; n];
                for t in 0..300 {
                    for me in 0..n {
                        for blocker in (0..n).filter(|j| *j != me) {
                            let b = state.players[blocker].pos;
                            let pos = state.players[me].pos;
                            let entries = Direction::ALL.map(|d| pos.step(d));
                            for entry in entries.into_iter().chain([b]) {
                                let a = layers.refuge(&kitchen, &state, me, blocker, entry);
                                // The lane read from the grid's bits is the kitchen's.
                                let (x, y) = (
                                    layers.lane(&kitchen, entry, pos),
                                    lane(&kitchen, entry, pos),
                                );
                                assert_eq!(x.cells[..x.len], y.cells[..y.len], "step {t}");
                                let z = scan.refuge(&kitchen, &state, me, blocker, entry);
                                assert_eq!(a, z, "step {t} seat {me} blocker {blocker}");
                                if a.is_some() {
                                    found += 1;
                                } else {
                                    none += 1;
                                }
                                // A search from elsewhere in between, as `distance` makes.
                                if let Some(r) = a {
                                    layers.distance(&kitchen, &state, me, r);
                                }
                            }
                        }
                    }
                    for (i, a) in agents.iter_mut().enumerate() {
                        joint[i] = a.act(&kitchen, &state, i, &mut rng);
                    }
                    kitchen.step(&mut state, &joint, &mut info);
                }
            }
        }
        assert!(found > 10_000, "{found} refuges found, {none} none");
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

    /// The bit-set search finds the queue search's distances on every shipped kitchen, from
    /// random cells with random chefs as walls, within every radius.
    #[test]
    fn bit_set_search_matches_the_queue_search() {
        let mut rng = AgentRng::seed_from_u64(5);
        for kitchen in kitchens() {
            let mut bfs = Bfs::default();
            bfs.know(&kitchen);
            let g = bfs
                .small()
                .expect("shipped kitchens have at most 128 cells");
            let (w, h) = (kitchen.width(), kitchen.height());
            let floor: Vec<u16> = (0..w * h)
                .filter(|i| g.floor & (1 << i) != 0)
                .map(|i| i as u16)
                .collect();
            assert!(!floor.is_empty());
            for _ in 0..400 {
                let start = floor[rng.gen_range(0..floor.len())];
                bfs.wall_cells.clear();
                for _ in 0..rng.gen_range(0..4) {
                    bfs.wall_cells.push(floor[rng.gen_range(0..floor.len())]);
                }
                let radius = [0, 1, 2, 3, 5, REFUGE_RADIUS, u16::MAX][rng.gen_range(0..7)];
                bfs.search_bits(g, w, h, start, radius);
                let bits = bfs.dist.clone();
                bfs.search_queue(w, h, start, radius);
                assert_eq!(
                    bits,
                    bfs.dist,
                    "{} from {start} r {radius}",
                    kitchen.layout().name
                );
            }
        }
    }
}
