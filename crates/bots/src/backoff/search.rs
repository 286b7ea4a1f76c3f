//! The back-off's breadth-first searches: distances from a cell with the other chefs as walls,
//! on bit sets for grids of at most 128 cells (every shipped kitchen), and the [`Terrain`] they
//! search, with the fields already searched kept per terrain so that most searches are lookups.
//!
//! [`super::BackOff`] asks four things of a search ([`Bfs::refuge`], [`Bfs::distance`],
//! [`Bfs::towards`], [`Bfs::detour`]); this module owns how they are answered fast and the same.

use super::lane::{lane, lane_on, Lane};
use super::{floor, held_by_another, manhattan, NO_CELL, REFUGE_RADIUS, RETREAT};
use kitchen::{Action, Direction, Kitchen, Pos, State, Tile};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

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

/// What the back-off's searches know of one terrain, built once and shared by every agent of
/// that terrain ([`super::BackOff::sharing`]; greedy's [`crate::GreedyShared`] holds one): each cell's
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
pub(super) struct Bfs {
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
    pub(super) fn forget(&mut self) {
        self.field_of = None;
    }

    /// Searches `terrain` from now on (until asked about another grid).
    pub(super) fn search_on(&mut self, terrain: Arc<Terrain>) {
        self.terrain = Some(terrain);
        self.field_of = None;
        self.current = None;
    }

    /// Makes `terrain` describe `kitchen`'s grid.
    #[inline]
    fn know(&mut self, kitchen: &Kitchen) {
        if self.terrain.as_ref().is_some_and(|t| t.is_of(kitchen)) {
            return;
        }
        self.search_on(Arc::new(Terrain::new(kitchen)));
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
    pub(super) fn distance(&mut self, kitchen: &Kitchen, state: &State, me: usize, to: Pos) -> u16 {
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
    pub(super) fn refuge(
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
    pub(super) fn detour(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        to: Pos,
    ) -> Option<Action> {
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
    pub(super) fn towards(
        &mut self,
        kitchen: &Kitchen,
        state: &State,
        me: usize,
        to: Pos,
    ) -> Action {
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

#[cfg(test)]
mod tests {
    use super::super::tests::{greedies_or_a_random_partner, kitchens};
    use super::*;
    use crate::AgentRng;
    use kitchen::StepInfo;
    use rand::{Rng, SeedableRng};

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
                                assert!(x.iter().eq(y.iter()), "step {t}");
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
