//! The engine: a layout compiled into lookup tables, and the step function.
//!
//! `step` follows the reference's `get_state_transition` (kitchen-rules.md 1.2): interacts in player
//! order from pre-move positions (in `interact.rs`), then movement with the all-or-nothing
//! collision rule, then the clock and cooking. Everything it needs is precomputed here so that a step
//! is a few table lookups and never allocates.

use crate::events::EventSet;
use crate::geom::{Action, Direction, Pos};
use crate::layout::Layout;
use crate::recipe::Recipe;
use crate::state::{Item, Player, Soup, State};
use crate::tile::Tile;
use crate::Error;

/// Most players a kitchen supports (the reference allows 1 to 9).
pub const MAX_PLAYERS: usize = 9;

/// What one step produced, per agent. Reused across steps so stepping never allocates.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StepInfo {
    /// Sparse (delivery) reward by agent; only the first `num_players` entries are used and written.
    pub sparse: [f64; MAX_PLAYERS],
    /// Shaped reward by agent.
    pub shaped: [f64; MAX_PLAYERS],
    /// Events by agent.
    pub events: [EventSet; MAX_PLAYERS],
}

impl StepInfo {
    /// Sum of the sparse rewards of the first `n` agents (the env's reward).
    pub fn sparse_total(&self, n: usize) -> f64 {
        self.sparse[..n].iter().sum()
    }

    /// Sum of the shaped rewards of the first `n` agents.
    pub fn shaped_total(&self, n: usize) -> f64 {
        self.shaped[..n].iter().sum()
    }
}

/// The state of one pot, as the reference's `get_pot_states` classifies it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum PotStatus {
    /// No soup.
    Empty,
    /// An idle soup with this many ingredients.
    Idle(u8),
    /// Cooking, not ready.
    Cooking,
    /// Ready to pick up with a dish.
    Ready,
}

/// `FACING[action][facing]`: the facing after the action (its direction, or unchanged).
const FACING: [[Direction; 4]; 6] = {
    let mut t = [Direction::ALL; 6];
    let mut a = 0;
    while a < 4 {
        t[a] = [Direction::ALL[a]; 4];
        a += 1;
    }
    t
};

/// Number of tile kinds (the length of the per-tile position table).
const TILE_KINDS: usize = 7;

/// What a step needs about a player's cell, precomputed from the terrain (which never changes).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Cell {
    /// `moves[action]`: where a player on this cell ends up after the action if nobody else is in the
    /// way (the neighbour if it is floor, else the same cell; STAY and INTERACT stay). One load
    /// instead of branches on random actions.
    moves: [Pos; 6],
    /// `acts[facing]`: bit `held_kind(held)` is set when an interact on the faced tile by a player
    /// holding that kind of item can change anything (see [`acts_mask`]); a clear bit is one of
    /// `interact`'s no-op cases, which the step then skips without computing the pot summary.
    acts: [u8; 4],
}

/// Index of what a player holds for [`Cell::acts`]: nothing, onion, tomato, dish, soup.
#[inline(always)]
fn held_kind(held: &Option<Item>) -> u32 {
    match held {
        None => 0,
        Some(Item::Onion) => 1,
        Some(Item::Tomato) => 2,
        Some(Item::Dish) => 3,
        Some(Item::Soup(_)) => 4,
    }
}

/// The held kinds (bits of [`held_kind`]) for which an interact on tile `t` is not a no-op: exactly
/// the arms of `interact`'s match that do something (a counter always might, since what it does
/// depends on what lies there; the pot's empty-handed arm only with the new dynamics).
fn acts_mask(t: Tile, old_dynamics: bool) -> u8 {
    const NONE: u8 = 1;
    const ONION: u8 = 2;
    const TOMATO: u8 = 4;
    const DISH: u8 = 8;
    const SOUP: u8 = 16;
    match t {
        Tile::Floor => 0,
        Tile::Counter => NONE | ONION | TOMATO | DISH | SOUP,
        Tile::OnionDispenser | Tile::TomatoDispenser | Tile::DishDispenser => NONE,
        Tile::Pot => ONION | TOMATO | DISH | if old_dynamics { 0 } else { NONE },
        Tile::Serving => SOUP,
    }
}

/// A layout compiled for fast stepping.
#[derive(Clone, Debug)]
pub struct Kitchen {
    layout: Layout,
    /// Cells of each tile kind in row-major order, indexed by `Tile as usize`.
    by_tile: [Vec<Pos>; TILE_KINDS],
    /// `times[onions][tomatoes]` copied out of the recipe book.
    times: [[u32; crate::MAX_INGREDIENTS + 1]; crate::MAX_INGREDIENTS + 1],
    /// Every legal recipe in recipe order (what an empty order list means).
    all_recipes: Vec<Recipe>,
    /// Room reserved for loose objects: one per counter and pot.
    object_capacity: usize,
    /// `cells[y * width + x]`: what a player standing on that cell needs each step, one 16-byte load
    /// (see [`Cell`]).
    cells: Vec<Cell>,
    /// The standard start state.
    start: State,
}

impl Kitchen {
    /// Compiles a layout; fails if its player count, dynamics or `start_state` are unusable.
    pub fn new(layout: Layout) -> Result<Kitchen, Error> {
        let name = layout.name.clone();
        let fail = |problem: String| Error::Layout {
            layout: name.clone(),
            problem,
        };
        let n = layout.start_positions.len();
        if n == 0 || n > MAX_PLAYERS {
            return Err(fail(format!("{n} players (1 to {MAX_PLAYERS} supported)")));
        }
        if layout.tiles.len() != layout.width * layout.height
            || layout.width > 255
            || layout.height > 255
        {
            return Err(fail(format!(
                "terrain is {} cells for {}x{} (at most 255x255)",
                layout.tiles.len(),
                layout.width,
                layout.height
            )));
        }
        let max = layout.recipes.max_ingredients;
        if max == 0 || max > crate::MAX_INGREDIENTS {
            return Err(fail(format!(
                "max_num_ingredients {max} (1 to {} supported)",
                crate::MAX_INGREDIENTS
            )));
        }
        let all_recipes = layout.recipes.all_recipes();
        // The reference asserts this in its constructor; an empty list means every recipe.
        if layout.old_dynamics {
            let orders: &[Recipe] = if layout.all_orders.is_empty() {
                &all_recipes
            } else {
                &layout.all_orders
            };
            if let Some(r) = orders.iter().find(|r| r.len() != 3) {
                return Err(fail(format!(
                    "old_dynamics needs every order to have 3 ingredients, but {} has {}",
                    crate::json::recipe_label(*r),
                    r.len()
                )));
            }
        }
        let mut by_tile: [Vec<Pos>; TILE_KINDS] = Default::default();
        for y in 0..layout.height {
            for x in 0..layout.width {
                let t = layout.tiles[y * layout.width + x];
                by_tile[t as usize].push(Pos::new(x as u8, y as u8));
            }
        }
        for (k, p) in layout.start_positions.iter().enumerate() {
            if layout.tile(*p) != Tile::Floor {
                return Err(fail(format!(
                    "player {} starts on a non-floor cell ({}, {})",
                    k + 1,
                    p.x,
                    p.y
                )));
            }
        }
        let object_capacity =
            by_tile[Tile::Counter as usize].len() + by_tile[Tile::Pot as usize].len();
        let cells = (0..layout.height)
            .flat_map(|y| (0..layout.width).map(move |x| Pos::new(x as u8, y as u8)))
            .map(|p| Cell {
                moves: Action::ALL.map(|a| match a.direction() {
                    Some(d) if layout.tile(p.step(d)) == Tile::Floor => p.step(d),
                    _ => p,
                }),
                acts: Direction::ALL
                    .map(|d| acts_mask(layout.tile(p.step(d)), layout.old_dynamics)),
            })
            .collect();
        let mut kitchen = Kitchen {
            cells,
            times: layout.recipes.times,
            layout,
            by_tile,
            all_recipes,
            object_capacity,
            start: State {
                players: Vec::new(),
                objects: Vec::new(),
                bonus_orders: Vec::new(),
                all_orders: Vec::new(),
                timestep: 0,
            },
        };
        kitchen.start = match kitchen.layout.start_state.clone() {
            Some(v) => kitchen
                .state_from_json(&v)
                .map_err(|e| fail(format!("start_state: {e}")))?,
            None => kitchen.standard_start(),
        };
        Ok(kitchen)
    }

    /// The grid's own start: players on their digits facing north, nothing held, no objects.
    fn standard_start(&self) -> State {
        let mut s = State {
            players: Vec::with_capacity(MAX_PLAYERS),
            objects: Vec::with_capacity(self.object_capacity),
            bonus_orders: self.layout.bonus_orders.clone(),
            all_orders: if self.layout.all_orders.is_empty() {
                self.all_recipes.clone()
            } else {
                self.layout.all_orders.clone()
            },
            timestep: 0,
        };
        s.players
            .extend(self.layout.start_positions.iter().map(|&pos| Player {
                pos,
                facing: Direction::North,
                held: None,
            }));
        s
    }

    /// The layout this kitchen was built from.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Number of players.
    #[inline]
    pub fn num_players(&self) -> usize {
        self.layout.start_positions.len()
    }

    /// Grid width (columns).
    #[inline]
    pub fn width(&self) -> usize {
        self.layout.width
    }

    /// Grid height (rows).
    #[inline]
    pub fn height(&self) -> usize {
        self.layout.height
    }

    /// The tile at `p` (cells outside the grid read as counters).
    #[inline]
    pub fn tile(&self, p: Pos) -> Tile {
        self.layout.tile(p)
    }

    /// Whether `p` is walkable floor.
    #[inline]
    pub fn is_floor(&self, p: Pos) -> bool {
        self.tile(p) == Tile::Floor
    }

    /// Cells holding tile `t`, in row-major order.
    #[inline]
    pub fn positions(&self, t: Tile) -> &[Pos] {
        &self.by_tile[t as usize]
    }

    /// Every legal recipe (1 to max ingredients), in recipe order.
    pub fn all_recipes(&self) -> &[Recipe] {
        &self.all_recipes
    }

    /// Most ingredients a pot takes.
    #[inline]
    pub fn max_ingredients(&self) -> usize {
        self.layout.recipes.max_ingredients
    }

    /// How many loose objects a state can hold at most (one per counter and pot).
    pub fn object_capacity(&self) -> usize {
        self.object_capacity
    }

    /// The standard start state (or the layout's own `start_state`), with room reserved so that
    /// stepping it never allocates.
    pub fn start_state(&self) -> State {
        let mut s = self.start.clone();
        self.reserve(&mut s);
        s
    }

    /// Resets `state` to the start state in place, reusing its buffers (no allocation once reserved).
    pub fn reset(&self, state: &mut State) {
        state.clone_from(&self.start);
        self.reserve(state);
    }

    /// Makes room in `state` for as many loose objects as this kitchen can hold (one per counter and
    /// pot), so stepping it never allocates.
    pub fn reserve(&self, state: &mut State) {
        let objs = self.object_capacity.saturating_sub(state.objects.len());
        state.objects.reserve(objs);
    }

    /// Advances `state` by one joint action in place, writing rewards and events to `info`.
    ///
    /// Panics if `joint.len()` differs from the number of players in `state`, or if there are more
    /// than [`MAX_PLAYERS`] (caller bugs: decode untrusted input with [`Kitchen::state_from_json`] and
    /// [`crate::joint_action_from_json`], which check both).
    pub fn step(&self, state: &mut State, joint: &[Action], info: &mut StepInfo) {
        let n = state.players.len();
        assert_eq!(
            joint.len(),
            n,
            "joint action length must equal the number of players"
        );
        assert!(n <= MAX_PLAYERS, "at most {MAX_PLAYERS} players");
        // Every classic kitchen has two players: a copy of the step for exactly two lets the compiler
        // unroll the per-player loops and keep the movement test in registers. Same code, same rules.
        if n == 2 {
            self.step_players(state, &joint[..2], info);
        } else {
            self.step_players(state, joint, info);
        }
    }

    /// The step after its checks, for `joint.len()` players (inlined into both of `step`'s calls).
    ///
    /// One read-only pass over the players gathers what both the interacts and the movement need
    /// from the pre-step state (interacts never move or turn anyone, so the proposed cells stay
    /// valid); then the interacts, then the movement's writes.
    #[inline(always)]
    fn step_players(&self, state: &mut State, joint: &[Action], info: &mut StepInfo) {
        // Whole fixed-size arrays: a few vector stores, where clearing `..n` was three `memset` calls.
        // Entries past `n` are never written, so they stay zero.
        info.sparse = [0.0; MAX_PLAYERS];
        info.shaped = [0.0; MAX_PLAYERS];
        info.events = [EventSet::default(); MAX_PLAYERS];
        let n = joint.len();
        let mut buf = [0u16; MAX_PLAYERS];
        let mut from = [0u16; MAX_PLAYERS];
        let mut facing = [Direction::North; MAX_PLAYERS];
        let proposed = &mut buf[..n];
        let from = &mut from[..n];
        let facing = &mut facing[..n];
        // Bit i: player i interacts and the interact is not one of `interact`'s no-op cases.
        let mut acting = 0u32;
        let w = self.layout.width;
        // Reads only: every store comes after the last read. Writing a facing here made the compiler's
        // widened read of the next player's position wait for that byte store (a store-forwarding
        // stall that was a third of the step's samples).
        for (i, (((p, a), (to, at)), f)) in state.players[..n]
            .iter()
            .zip(joint)
            .zip(proposed.iter_mut().zip(from.iter_mut()))
            .zip(facing.iter_mut())
            .enumerate()
        {
            let (x, y) = (p.pos.x as usize, p.pos.y as usize);
            let (dest, acts) = match self.cells.get(y * w + x) {
                Some(cell) if x < w => (cell.moves[a.index()], cell.acts[p.facing.index()]),
                // Off the grid (only a hand-built state): no table entry, the rules themselves.
                _ => (
                    match a.direction() {
                        Some(d) if self.is_floor(p.pos.step(d)) => p.pos.step(d),
                        _ => p.pos,
                    },
                    acts_mask(self.tile(p.pos.step(p.facing)), self.layout.old_dynamics),
                ),
            };
            *to = dest.word();
            *at = p.pos.word();
            // A move or a turn faces its direction; a table, not a branch on the random action.
            *f = FACING[a.index()][p.facing.index()];
            let may = (acts as u32 >> held_kind(&p.held)) & 1;
            acting |= (may & (*a == Action::Interact) as u32) << i;
        }
        if acting != 0 {
            self.interacts(state, acting, info);
        }
        self.move_players(state, proposed, from, facing);
        self.environment_effects(state);
    }

    /// The interacts of the players whose bit is set in `acting`, in player order, against the pots as
    /// they were before the first (1.2). Out of line: it runs on a minority of random steps, and
    /// keeping it apart leaves the movement and cooking path with few registers to save. Players
    /// whose interact is a no-op (their bit is clear) are skipped, which changes nothing: `interact`
    /// reads only, and the pot summary is pure.
    #[inline(never)]
    fn interacts(&self, state: &mut State, mut acting: u32, info: &mut StepInfo) {
        let pots = self.pot_summary(state);
        while acting != 0 {
            let i = acting.trailing_zeros() as usize;
            acting &= acting - 1;
            self.interact(state, i, &pots, info);
        }
    }

    /// Moves and turns every player to the cells and facings proposed from the pre-step state; if
    /// any two would end on one cell or swap cells, nobody moves (orientations still change), as in
    /// the reference's `_handle_collisions` (1.4).
    ///
    /// Branch-free on the random part: the collision test ORs every pair's verdict (no early exit) and
    /// the new cells are selected with a mask, because whether a random joint action moves or
    /// collides cannot be predicted and each mispredicted branch cost more than the whole test.
    /// When nobody moves the proposed cells are the current ones, so writing them changes nothing.
    #[inline(always)]
    fn move_players(
        &self,
        state: &mut State,
        proposed: &[u16],
        from: &[u16],
        facing: &[Direction],
    ) {
        let n = proposed.len();
        let mut blocked = false;
        for i in 0..n {
            for j in i + 1..n {
                let same_cell = proposed[i] == proposed[j];
                let swap = (proposed[i] == from[j]) & (proposed[j] == from[i]);
                blocked |= same_cell | swap;
            }
        }
        // All ones keeps the old cells, all zeros takes the proposed ones.
        let keep = (blocked as u16).wrapping_neg();
        for ((p, (to, at)), f) in state.players[..n]
            .iter_mut()
            .zip(proposed.iter().zip(from.iter()))
            .zip(facing.iter())
        {
            p.pos = Pos::from_word((*at & keep) | (*to & !keep));
            p.facing = *f;
        }
    }

    /// The clock and cooking (1.5): every loose soup, in pots or on counters, cooks one tick; with old
    /// dynamics an idle soup with exactly three ingredients starts first.
    #[inline(always)]
    fn environment_effects(&self, state: &mut State) {
        state.timestep += 1;
        let old = self.layout.old_dynamics;
        for o in state.objects.iter_mut() {
            if let Item::Soup(soup) = &mut o.item {
                if old && soup.cooking_tick < 0 && soup.len == 3 {
                    soup.cooking_tick = 0;
                }
                if soup.cooking_tick >= 0 {
                    // Adds 0 once ready: no branch that flips when a soup finishes.
                    soup.cooking_tick += ((soup.cooking_tick as u32) < self.cook_time(soup)) as i32;
                }
            }
        }
    }

    /// The status of the pot at `pot` in `state`.
    #[inline]
    pub fn pot_status(&self, state: &State, pot: Pos) -> PotStatus {
        match state.object_at(pot).map(|o| &o.item) {
            Some(Item::Soup(s)) => self.soup_status(s),
            _ => PotStatus::Empty,
        }
    }

    /// How a soup classifies: idle with its ingredient count, cooking, or ready.
    #[inline]
    pub fn soup_status(&self, soup: &Soup) -> PotStatus {
        if soup.is_idle() {
            PotStatus::Idle(soup.len)
        } else if self.is_ready(soup) {
            PotStatus::Ready
        } else {
            PotStatus::Cooking
        }
    }

    /// The cook time of a soup (its recipe's time; 0-ingredient soups never cook).
    #[inline]
    pub fn cook_time(&self, soup: &Soup) -> u32 {
        let r = soup.recipe();
        self.times[r.onions as usize][r.tomatoes as usize]
    }

    /// Whether a soup has finished cooking.
    #[inline]
    pub fn is_ready(&self, soup: &Soup) -> bool {
        soup.cooking_tick >= 0 && soup.cooking_tick as u32 >= self.cook_time(soup)
    }

    /// Whether a soup is cooking and not yet ready.
    pub fn is_cooking(&self, soup: &Soup) -> bool {
        soup.cooking_tick >= 0 && !self.is_ready(soup)
    }

    /// Whether a pot with this soup takes no more ingredients (cooking, ready, or at the maximum).
    #[inline]
    pub fn is_full(&self, soup: &Soup) -> bool {
        !soup.is_idle() || soup.len as usize >= self.max_ingredients()
    }

    /// The reward for delivering `recipe` in `state` (`get_recipe_value`, 1.3): 0 unless ordered,
    /// `order_bonus` times the value for a bonus order, else the value.
    pub fn recipe_value(&self, state: &State, recipe: Recipe) -> f64 {
        let ordered = if state.all_orders.is_empty() {
            !recipe.is_empty() && recipe.len() <= self.max_ingredients()
        } else {
            state.all_orders.contains(&recipe)
        };
        if !ordered {
            return 0.0;
        }
        let value = self.layout.recipes.value(recipe);
        if state.bonus_orders.contains(&recipe) {
            self.layout.order_bonus * value
        } else {
            value
        }
    }

    /// The value the reference's potting classification sees for a pot holding `onions`/`tomatoes`
    /// (possibly none): `get_optimal_possible_recipe` searches every recipe reachable by adding
    /// ingredients for one worth more than 0 (strict `>`, so a NaN from `inf * 0` never wins), and
    /// `get_recipe_value` of the winner; with no winner, the value of the pot's own recipe (0 if empty).
    pub fn best_reachable_value(&self, state: &State, onions: u8, tomatoes: u8) -> f64 {
        let mut best = 0.0;
        let mut found = false;
        for r in &self.all_recipes {
            if r.onions >= onions && r.tomatoes >= tomatoes {
                let v = self.recipe_value(state, *r);
                if v > best {
                    best = v;
                    found = true;
                }
            }
        }
        if found || onions + tomatoes == 0 {
            best
        } else {
            self.recipe_value(state, Recipe::new(onions, tomatoes))
        }
    }
}

#[cfg(test)]
mod tests;
