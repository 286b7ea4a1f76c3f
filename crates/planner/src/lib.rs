//! The reference's single-agent `MotionPlanner` (kitchen-rules.md 4.1), built from terrain alone.
//!
//! It is its own crate because both the scripted bots and the reference's featurized observation
//! encoding (`encodings`, which the learned bots read) ask it for plan costs; neither should own it.
//!
//! Nodes are (floor cell, orientation) pairs, indexed as the reference does: floor cells in row-major
//! order, times N, S, E, W. Every action is an edge of cost 1 (STAY and INTERACT are self-loops), so
//! all-pairs shortest paths are one BFS per node, stored as a flat `u16` matrix. Plans are not stored:
//! the first action of a plan is recovered on demand with the reference's tie-break (scan successors in
//! increasing node index, take the strictly smallest remaining distance), which makes building cheap
//! and querying O(1). Agents that ask for first actions every step get them from a table built on the
//! first such query ([`MotionPlanner::first_action`]), so planners that only answer costs (the
//! featurized encoding's) never pay for it.

#![warn(missing_docs)]

use kitchen::{Action, Direction, Layout, Pos, Tile};
use std::sync::OnceLock;

/// Index of a (floor cell, orientation) node.
pub type NodeId = u16;

/// Marks "no floor cell here" and "unreachable".
const NONE: u16 = u16::MAX;

/// A shortest-path motion planner over one layout's terrain.
#[derive(Clone, Debug)]
pub struct MotionPlanner {
    /// The terrain (a copy of the layout it was built from).
    layout: Layout,
    /// Tile index -> floor cell index, or `NONE`.
    cell_of: Vec<u16>,
    /// Floor cells in row-major order.
    cells: Vec<Pos>,
    /// Connected component of each floor cell.
    component: Vec<u16>,
    /// Tile index -> whether a counter there counts as a motion goal.
    counter_goal: Vec<bool>,
    /// Successor node of each node under each of the six actions.
    succ: Vec<[NodeId; 6]>,
    /// The same rows sorted by node index: the order the reference's path tie-break scans them in
    /// (sorted once here rather than on every query).
    succ_sorted: Vec<[NodeId; 6]>,
    /// `dist[a * n + b]`: fewest actions from node a to node b (`NONE` if unreachable).
    dist: Vec<u16>,
    /// Per node: whether it is a valid motion goal (terrain only, so decided once).
    valid_goal: Vec<bool>,
    /// Every tile's valid goals reachable within each floor component, in
    /// [`MotionPlanner::goals_for`] order: `reach_goals[reach_range[comp * tiles + tile]]`.
    reach_goals: Vec<NodeId>,
    /// `(start, len)` into `reach_goals`, by component and tile index.
    reach_range: Vec<(u32, u8)>,
    /// The first action of every plan, built on the first [`MotionPlanner::first_action`].
    first: OnceLock<FirstActions>,
}

/// The first action of the reference's plan from every node to every valid goal.
#[derive(Clone, Debug)]
struct FirstActions {
    /// Node -> its column among the valid goals, or `NONE` for an invalid goal.
    column: Vec<u16>,
    /// How many valid goals (columns) there are.
    columns: usize,
    /// `table[start * columns + column]`: an index into [`Action::ALL`], or [`NO_PLAN`].
    table: Vec<u8>,
}

/// A table entry for "no plan": the goal is not reachable from the start.
const NO_PLAN: u8 = u8::MAX;

/// A full plan to a goal, as the reference's `get_plan` returns it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// Moves, an optional final turn, then INTERACT.
    pub actions: Vec<Action>,
    /// The (position, orientation) after each action.
    pub path: Vec<(Pos, Direction)>,
}

impl Plan {
    /// `len(actions)`, the reference's `plan_cost` (the interact included).
    pub fn cost(&self) -> usize {
        self.actions.len()
    }
}

impl MotionPlanner {
    /// Builds the planner; counters at `counter_goals` may be faced as goals (the reference's
    /// `counter_goals`; pass `&[]` for `NO_COUNTERS_PARAMS`).
    pub fn new(layout: &Layout, counter_goals: &[Pos]) -> MotionPlanner {
        let mut cell_of = vec![NONE; layout.tiles.len()];
        let mut cells = Vec::new();
        for y in 0..layout.height {
            for x in 0..layout.width {
                let p = Pos::new(x as u8, y as u8);
                if layout.tile(p) == Tile::Floor {
                    cell_of[y * layout.width + x] = cells.len() as u16;
                    cells.push(p);
                }
            }
        }
        let mut counter_goal = vec![false; layout.tiles.len()];
        for &p in counter_goals {
            if let Some(i) = layout
                .index(p)
                .filter(|&i| layout.tiles[i] == Tile::Counter)
            {
                counter_goal[i] = true;
            }
        }
        let mut planner = MotionPlanner {
            layout: layout.clone(),
            cell_of,
            cells,
            component: Vec::new(),
            counter_goal,
            succ: Vec::new(),
            succ_sorted: Vec::new(),
            dist: Vec::new(),
            valid_goal: Vec::new(),
            reach_goals: Vec::new(),
            reach_range: Vec::new(),
            first: OnceLock::new(),
        };
        planner.build_successors();
        planner.build_components();
        planner.build_distances();
        planner.build_goals();
        planner
    }

    fn build_goals(&mut self) {
        self.valid_goal = (0..self.succ.len())
            .map(|g| self.check_valid_goal(g as NodeId))
            .collect();
        let tiles = self.layout.tiles.len();
        let comps = self
            .component
            .iter()
            .map(|c| *c as usize + 1)
            .max()
            .unwrap_or(0);
        let mut goals = Vec::new();
        let mut ranges = Vec::with_capacity(comps * tiles);
        for comp in 0..comps {
            for t in 0..tiles {
                let feature =
                    Pos::new((t % self.layout.width) as u8, (t / self.layout.width) as u8);
                let start = goals.len();
                goals.extend(self.goals_for(feature).filter(|g| {
                    self.valid_goal[*g as usize] && self.component[*g as usize / 4] as usize == comp
                }));
                ranges.push((start as u32, (goals.len() - start) as u8));
            }
        }
        self.reach_goals = goals;
        self.reach_range = ranges;
    }

    fn build_first_actions(&self) -> FirstActions {
        let n = self.succ.len();
        let goals: Vec<NodeId> = (0..n as NodeId)
            .filter(|g| self.valid_goal[*g as usize])
            .collect();
        let mut column = vec![NONE; n];
        for (c, g) in goals.iter().enumerate() {
            column[*g as usize] = c as u16;
        }
        let columns = goals.len();
        let mut table = vec![NO_PLAN; n * columns];
        for s in 0..n {
            for (c, g) in goals.iter().enumerate() {
                if let Some(a) = self.plan_first_action(s as NodeId, *g) {
                    table[s * columns + c] = a.index() as u8;
                }
            }
        }
        FirstActions {
            column,
            columns,
            table,
        }
    }

    /// Whether this planner is the one `MotionPlanner::new(layout, counter_goals)` builds: the same
    /// terrain and the same counters as goals (so agents may share it).
    pub fn plans_for(&self, layout: &Layout, counter_goals: &[Pos]) -> bool {
        let mut counters = vec![false; layout.tiles.len()];
        for &p in counter_goals {
            if let Some(i) = layout
                .index(p)
                .filter(|&i| layout.tiles[i] == Tile::Counter)
            {
                counters[i] = true;
            }
        }
        self.layout.width == layout.width
            && self.layout.height == layout.height
            && self.layout.tiles == layout.tiles
            && self.counter_goal == counters
    }

    /// Every counter of `layout`, the goals of [`MotionPlanner::with_all_counters`].
    pub fn all_counters(layout: &Layout) -> Vec<Pos> {
        (0..layout.height)
            .flat_map(|y| (0..layout.width).map(move |x| Pos::new(x as u8, y as u8)))
            .filter(|p| layout.tile(*p) == Tile::Counter)
            .collect()
    }

    /// A planner where every counter may be faced as a goal (for passing items across counters).
    pub fn with_all_counters(layout: &Layout) -> MotionPlanner {
        MotionPlanner::new(layout, &MotionPlanner::all_counters(layout))
    }

    fn build_successors(&mut self) {
        let n = self.cells.len() * 4;
        self.succ = Vec::with_capacity(n);
        for node in 0..n {
            let (pos, _) = self.pos_facing(node as NodeId);
            let mut row = [node as NodeId; 6];
            for d in Direction::ALL {
                let target = pos.step(d);
                let cell = match self.cell_index(target) {
                    Some(c) => c,
                    None => self.cell_index(pos).expect("node cell is floor"),
                };
                row[d.index()] = (cell * 4 + d.index()) as NodeId;
            }
            self.succ.push(row);
            row.sort_unstable();
            self.succ_sorted.push(row);
        }
    }

    fn build_components(&mut self) {
        let f = self.cells.len();
        self.component = vec![NONE; f];
        let mut next = 0u16;
        let mut stack = Vec::new();
        for start in 0..f {
            if self.component[start] != NONE {
                continue;
            }
            self.component[start] = next;
            stack.push(start);
            while let Some(c) = stack.pop() {
                for d in Direction::ALL {
                    if let Some(nb) = self.cell_index(self.cells[c].step(d)) {
                        if self.component[nb] == NONE {
                            self.component[nb] = next;
                            stack.push(nb);
                        }
                    }
                }
            }
            next += 1;
        }
    }

    fn build_distances(&mut self) {
        let n = self.succ.len();
        self.dist = vec![NONE; n * n];
        let mut queue = vec![0 as NodeId; n];
        for src in 0..n {
            let row = &mut self.dist[src * n..(src + 1) * n];
            row[src] = 0;
            queue[0] = src as NodeId;
            let (mut head, mut tail) = (0, 1);
            while head < tail {
                let u = queue[head] as usize;
                head += 1;
                let du = row[u];
                for &v in &self.succ[u][..4] {
                    if row[v as usize] == NONE {
                        row[v as usize] = du + 1;
                        queue[tail] = v;
                        tail += 1;
                    }
                }
            }
        }
    }

    /// Number of nodes (4 per floor cell).
    #[inline]
    pub fn num_nodes(&self) -> usize {
        self.succ.len()
    }

    /// Floor cells in row-major order (the node order, divided by 4).
    #[inline]
    pub fn cells(&self) -> &[Pos] {
        &self.cells
    }

    /// The floor-cell index of `p`, if `p` is floor.
    #[inline]
    pub fn cell_index(&self, p: Pos) -> Option<usize> {
        match self.cell_of[self.layout.index(p)?] {
            NONE => None,
            c => Some(c as usize),
        }
    }

    /// The terrain at `p` (outside the grid reads as a counter).
    #[inline]
    pub fn tile(&self, p: Pos) -> Tile {
        self.layout.tile(p)
    }

    /// The node for standing on `pos` facing `dir`, if `pos` is floor.
    #[inline]
    pub fn node(&self, pos: Pos, dir: Direction) -> Option<NodeId> {
        self.cell_index(pos)
            .map(|c| (c * 4 + dir.index()) as NodeId)
    }

    /// The (position, orientation) of a node.
    #[inline]
    pub fn pos_facing(&self, node: NodeId) -> (Pos, Direction) {
        let n = node as usize;
        (self.cells[n / 4], Direction::ALL[n % 4])
    }

    /// The connected component of floor cell `p` (None for non-floor).
    #[inline]
    pub fn component(&self, p: Pos) -> Option<u16> {
        self.cell_index(p).map(|c| self.component[c])
    }

    /// The connected component of node `node`'s floor cell.
    #[inline]
    pub fn component_of(&self, node: NodeId) -> u16 {
        self.component[node as usize / 4]
    }

    /// Fewest actions from node `a` to node `b` (moves and turns), if reachable.
    #[inline]
    pub fn distance(&self, a: NodeId, b: NodeId) -> Option<u16> {
        match self.dist_row(a)[b as usize] {
            NONE => None,
            d => Some(d),
        }
    }

    /// Fewest actions from node `a` to every node (`NONE`: unreachable).
    #[inline]
    fn dist_row(&self, a: NodeId) -> &[u16] {
        let n = self.succ.len();
        &self.dist[a as usize * n..(a as usize + 1) * n]
    }

    /// [`MotionPlanner::plan_cost`] to `goal` from the start whose [`MotionPlanner::dist_row`] is
    /// `row`.
    #[inline]
    fn plan_cost_in(&self, row: &[u16], goal: NodeId) -> Option<u32> {
        match row[goal as usize] {
            d if d != NONE && self.is_valid_goal(goal) => Some(d as u32 + 1),
            _ => None,
        }
    }

    /// The reference's `is_valid_motion_goal`: floor, facing non-floor terrain, and a counter only if it
    /// is one of the counter goals.
    #[inline]
    pub fn is_valid_goal(&self, goal: NodeId) -> bool {
        self.valid_goal[goal as usize]
    }

    /// [`MotionPlanner::is_valid_goal`] from the terrain (what the build stores per node).
    fn check_valid_goal(&self, goal: NodeId) -> bool {
        let (pos, dir) = self.pos_facing(goal);
        let faced = pos.step(dir);
        match self.tile(faced) {
            Tile::Floor => false,
            Tile::Counter => self
                .layout
                .index(faced)
                .is_some_and(|i| self.counter_goal[i]),
            _ => true,
        }
    }

    /// The reference's `is_valid_motion_start_goal_pair`: a valid goal in the start's component.
    #[inline]
    pub fn is_valid_pair(&self, start: NodeId, goal: NodeId) -> bool {
        self.is_valid_goal(goal) && self.distance(start, goal).is_some()
    }

    /// The reference's `plan_cost` (moves + turn + 1 interact), or None for an invalid pair.
    #[inline]
    pub fn plan_cost(&self, start: NodeId, goal: NodeId) -> Option<u32> {
        self.plan_cost_in(self.dist_row(start), goal)
    }

    /// The reference's `get_gridworld_distance` (plan cost minus the interact).
    #[inline]
    pub fn gridworld_distance(&self, start: NodeId, goal: NodeId) -> Option<u32> {
        self.plan_cost(start, goal).map(|c| c - 1)
    }

    /// The reference's `get_gridworld_pos_distance`: the smallest gridworld distance over all start and
    /// goal orientations whose pair is valid.
    pub fn pos_distance(&self, from: Pos, to: Pos) -> Option<u32> {
        let mut best = None;
        for d1 in Direction::ALL {
            for d2 in Direction::ALL {
                let (Some(a), Some(b)) = (self.node(from, d1), self.node(to, d2)) else {
                    continue;
                };
                if let Some(c) = self.gridworld_distance(a, b) {
                    if best.is_none_or(|b| c < b) {
                        best = Some(c);
                    }
                }
            }
        }
        best
    }

    /// The next node on the reference's path from `from` to `goal` (lowest-index successor among those
    /// with the strictly smallest remaining distance), or None if `goal` is unreachable or reached.
    #[inline]
    fn next_node(&self, from: NodeId, goal: NodeId) -> Option<NodeId> {
        if from == goal {
            return None;
        }
        let n = self.succ.len();
        let succ = self.succ_sorted[from as usize];
        let mut best: Option<(u16, NodeId)> = None;
        for s in succ {
            let d = self.dist[s as usize * n + goal as usize];
            if d != NONE && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, s));
            }
        }
        best.map(|(_, s)| s)
    }

    /// The action that leads from `from` to its neighbour `to`.
    #[inline]
    fn action_between(&self, from: NodeId, to: NodeId) -> Action {
        let (p0, _) = self.pos_facing(from);
        let (p1, d1) = self.pos_facing(to);
        if p0 == p1 {
            return Action::from_direction(d1);
        }
        let dir = Direction::ALL
            .into_iter()
            .find(|d| p0.step(*d) == p1)
            .expect("successor cells are adjacent");
        Action::from_direction(dir)
    }

    /// The first action of the reference's plan from `start` to `goal` (INTERACT when already there),
    /// or None for an invalid pair. The first call builds a table of every pair's answer.
    #[inline]
    pub fn first_action(&self, start: NodeId, goal: NodeId) -> Option<Action> {
        let f = self.first.get_or_init(|| self.build_first_actions());
        let column = f.column[goal as usize];
        if column == NONE {
            return None;
        }
        match f.table[start as usize * f.columns + column as usize] {
            NO_PLAN => None,
            a => Some(Action::ALL[a as usize]),
        }
    }

    /// [`MotionPlanner::first_action`] worked out from the distances (what the table holds).
    fn plan_first_action(&self, start: NodeId, goal: NodeId) -> Option<Action> {
        if !self.is_valid_pair(start, goal) {
            return None;
        }
        Some(match self.next_node(start, goal) {
            None => Action::Interact,
            Some(next) => self.action_between(start, next),
        })
    }

    /// The reference's full plan from `start` to `goal` (None for an invalid pair).
    pub fn plan(&self, start: NodeId, goal: NodeId) -> Option<Plan> {
        if !self.is_valid_pair(start, goal) {
            return None;
        }
        let mut actions = Vec::new();
        let mut path = Vec::new();
        let mut cur = start;
        while let Some(next) = self.next_node(cur, goal) {
            actions.push(self.action_between(cur, next));
            path.push(self.pos_facing(next));
            cur = next;
        }
        actions.push(Action::Interact);
        path.push(self.pos_facing(goal));
        Some(Plan { actions, path })
    }

    /// The reference's `motion_goals_for_pos`: for each direction d (N, S, E, W) with floor at
    /// `feature + d`, the node standing there facing back at the feature. Validity is not checked.
    #[inline]
    pub fn goals_for(&self, feature: Pos) -> impl Iterator<Item = NodeId> + '_ {
        Direction::ALL.into_iter().filter_map(move |d| {
            let (fx, fy) = (feature.x as i16, feature.y as i16);
            let (dx, dy) = d.vector();
            let (x, y) = (fx + dx as i16, fy + dy as i16);
            if x < 0 || y < 0 {
                return None;
            }
            self.node(Pos::new(x as u8, y as u8), d.opposite())
        })
    }

    /// [`MotionPlanner::goals_for`] `feature`, keeping those that make a valid pair with `start` (the
    /// reference's `motion_goals_for_pos` filtered by `is_valid_motion_start_goal_pair`), listed once
    /// when the planner is built. Empty for a feature off the grid.
    #[inline]
    pub fn reachable_goals(&self, start: NodeId, feature: Pos) -> &[NodeId] {
        let Some(t) = self.layout.index(feature) else {
            return &[];
        };
        let comp = self.component[start as usize / 4];
        let (at, len) = self.reach_range[comp as usize * self.layout.tiles.len() + t];
        &self.reach_goals[at as usize..at as usize + len as usize]
    }

    /// The reference's `min_cost_to_feature(with_argmin=True)`: the smallest plan cost from `start` to
    /// any valid goal of the features, first in list order on ties, with the feature it belongs to.
    pub fn min_cost_to_feature(&self, start: NodeId, features: &[Pos]) -> Option<(u32, Pos)> {
        let mut best: Option<(u32, Pos)> = None;
        for &f in features {
            for g in self.goals_for(f) {
                if let Some(c) = self.plan_cost(start, g) {
                    if best.is_none_or(|(bc, _)| c < bc) {
                        best = Some((c, f));
                    }
                }
            }
        }
        best
    }

    /// Every valid goal of `features` with the feature it faces, in the order
    /// [`MotionPlanner::min_cost_to_feature`] scans them. Validity is terrain only, so a caller that
    /// asks the same question every step can compute this once and use
    /// [`MotionPlanner::min_cost_to_goals`].
    pub fn feature_goals(&self, features: &[Pos]) -> Vec<(NodeId, Pos)> {
        features
            .iter()
            .flat_map(|&f| self.goals_for(f).map(move |g| (g, f)))
            .filter(|(g, _)| self.is_valid_goal(*g))
            .collect()
    }

    /// [`MotionPlanner::min_cost_to_feature`] over goals listed by [`MotionPlanner::feature_goals`]:
    /// the same answer, without rebuilding the goal list.
    #[inline]
    pub fn min_cost_to_goals(&self, start: NodeId, goals: &[(NodeId, Pos)]) -> Option<(u32, Pos)> {
        let n = self.succ.len();
        let row = &self.dist[start as usize * n..(start as usize + 1) * n];
        let mut best: Option<(u32, Pos)> = None;
        for &(g, f) in goals {
            let d = row[g as usize];
            if d != NONE {
                let c = d as u32 + 1;
                if best.is_none_or(|(bc, _)| c < bc) {
                    best = Some((c, f));
                }
            }
        }
        best
    }

    /// The cheapest valid goal among `goals` from `start` (strict `<`, first in list order wins), with
    /// its plan cost: the reference's `get_lowest_cost_action_and_goal`.
    #[inline]
    pub fn best_goal(&self, start: NodeId, goals: &[NodeId]) -> Option<(NodeId, u32)> {
        // `plan_cost` with the start's row of distances looked up once.
        let row = self.dist_row(start);
        let mut best: Option<(NodeId, u32)> = None;
        for &g in goals {
            if let Some(c) = self.plan_cost_in(row, g) {
                if best.is_none_or(|(_, bc)| c < bc) {
                    best = Some((g, c));
                }
            }
        }
        best
    }
}
