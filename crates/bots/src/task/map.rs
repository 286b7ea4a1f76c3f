//! What a task bot knows about a kitchen before the game starts: features, reachability, which
//! counters join which regions, where to park, and whether staging ingredients on a counter pays.

use crate::greedy::Features;
use crate::planner::{MotionPlanner, NodeId};
use kitchen::{Item, Kitchen, Pos, Tile};
use std::sync::Arc;

/// A counter worth staging ingredients on, with the goal to place from and the goal to take from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageCounter {
    /// The counter cell.
    pub counter: Pos,
    /// Where to stand to put an ingredient down (the dispenser side).
    pub place_from: NodeId,
    /// Where to stand to take it up again (the pot side).
    pub take_from: NodeId,
}

/// Static knowledge about one kitchen.
#[derive(Clone, Debug)]
pub struct Map {
    /// Planner where every counter is a valid goal (terrain only: bots of one layout share it).
    pub planner: Arc<MotionPlanner>,
    /// Feature cells in row-major order.
    pub f: Features,
    /// The ingredient the bots cook with (onion if there is an onion dispenser, else tomato).
    pub ingredient: Item,
    /// Dispensers of that ingredient.
    pub ing_disp: Vec<Pos>,
    /// For each counter (row-major), the bitmask of floor components next to it.
    pub counter_comps: Vec<(Pos, u64)>,
    /// Per floor cell: how much standing there gets in the way (goal cells of pots and serving
    /// cells count most, dispensers less).
    pub crowding: Vec<u8>,
    /// Counters where staging ingredients beats carrying them one at a time (best first, up to 3;
    /// empty unless the best one saves at least 10%).
    pub stage: Vec<StageCounter>,
}

impl Map {
    /// Builds the map for `kitchen`.
    pub fn new(kitchen: &Kitchen) -> Map {
        Map::with_planner(
            kitchen,
            Arc::new(MotionPlanner::with_all_counters(kitchen.layout())),
        )
    }

    /// Builds the map for `kitchen` on `planner`, which must be
    /// `MotionPlanner::with_all_counters(kitchen.layout())` (other bots may share it).
    ///
    /// Panics if it is not.
    pub fn with_planner(kitchen: &Kitchen, planner: Arc<MotionPlanner>) -> Map {
        let layout = kitchen.layout();
        assert!(
            planner.plans_for(layout, &MotionPlanner::all_counters(layout)),
            "task bot: the planner was built for another layout or other counter goals"
        );
        let f = Features::of(kitchen);
        let (ingredient, ing_disp) = if f.onion_dispensers.is_empty() {
            (Item::Tomato, f.tomato_dispensers.clone())
        } else {
            (Item::Onion, f.onion_dispensers.clone())
        };
        let mut crowding = vec![0u8; planner.cells().len()];
        let mut mark = |feats: &[Pos], w: u8| {
            for &p in feats {
                for g in planner.goals_for(p) {
                    let c = planner.cell_index(planner.pos_facing(g).0).expect("floor");
                    crowding[c] = crowding[c].max(w);
                }
            }
        };
        mark(&f.pots, 3);
        mark(&f.serving, 3);
        mark(&f.dish_dispensers, 2);
        mark(&ing_disp, 2);
        let counter_comps = f
            .counters
            .iter()
            .map(|&c| {
                let mask = planner.goals_for(c).fold(0u64, |m, g| {
                    let comp = planner.component(planner.pos_facing(g).0).expect("floor");
                    m | 1u64 << comp.min(63)
                });
                (c, mask)
            })
            .collect();
        let mut map = Map {
            planner,
            f,
            ingredient,
            ing_disp,
            counter_comps,
            crowding,
            stage: Vec::new(),
        };
        map.stage = map.find_stage_counters();
        map
    }

    /// Whether some goal of `feature` lies in component `comp`.
    pub fn reachable(&self, feature: Pos, comp: u16) -> bool {
        self.planner
            .goals_for(feature)
            .any(|g| self.planner.component(self.planner.pos_facing(g).0) == Some(comp))
    }

    /// Components from which `feature` can be used, as a bitmask.
    pub fn comps_of(&self, feature: Pos) -> u64 {
        self.planner.goals_for(feature).fold(0u64, |m, g| {
            let comp = self
                .planner
                .component(self.planner.pos_facing(g).0)
                .expect("floor");
            m | 1u64 << comp.min(63)
        })
    }

    /// Cheapest plan cost from `start` to using any of `features` (None if none is reachable).
    pub fn cost_to_any(&self, start: NodeId, features: &[Pos]) -> Option<u32> {
        features
            .iter()
            .flat_map(|&p| self.planner.goals_for(p))
            .filter_map(|g| self.planner.plan_cost(start, g))
            .min()
    }

    /// Counters for the stage-then-feed strategy: if the best one costs under 90% of carrying per
    /// ingredient, it and up to two more that beat carrying at all.
    ///
    /// Per ingredient, carrying costs a dispenser→pot→dispenser round trip. Staging costs a
    /// dispenser→counter→dispenser round trip on one side, a counter→pot→counter round trip on the
    /// other, and a third of one walk between the sides and back (batches of three).
    fn find_stage_counters(&self) -> Vec<StageCounter> {
        let p = &self.planner;
        let src: Vec<NodeId> = self.ing_disp.iter().flat_map(|&d| p.goals_for(d)).collect();
        let pots: Vec<NodeId> = self.f.pots.iter().flat_map(|&d| p.goals_for(d)).collect();
        let round =
            |a: NodeId, b: NodeId| -> Option<u32> { Some(p.plan_cost(a, b)? + p.plan_cost(b, a)?) };
        let best_round =
            |from: &[NodeId], x: NodeId| from.iter().filter_map(|&s| round(s, x)).min();
        let direct = src.iter().filter_map(|&s| best_round(&pots, s)).min();
        let Some(direct) = direct else {
            return Vec::new();
        };
        let mut found: Vec<(u32, StageCounter)> = Vec::new();
        for &c in &self.f.counters {
            let goals: Vec<NodeId> = p.goals_for(c).collect();
            let mut best: Option<(u32, StageCounter)> = None;
            for &a in &goals {
                for &b in &goals {
                    let (Some(side_a), Some(side_b)) = (best_round(&src, a), best_round(&pots, b))
                    else {
                        continue;
                    };
                    let Some(walk) = round(a, b) else { continue };
                    if a == b || walk <= 4 {
                        continue;
                    }
                    // Scaled by 3: three ingredients per batch share one walk there and back.
                    let per3 = 3 * (side_a + side_b) + walk;
                    if best.is_none_or(|(bc, _)| per3 < bc) {
                        let sc = StageCounter {
                            counter: c,
                            place_from: a,
                            take_from: b,
                        };
                        best = Some((per3, sc));
                    }
                }
            }
            if let Some((per3, sc)) = best {
                if per3 < 3 * direct {
                    found.push((per3, sc));
                }
            }
        }
        found.sort_by_key(|(c, _)| *c);
        // Staging must clearly pay on the best counter; the batch is then filled up with any
        // counter that still beats carrying.
        match found.first() {
            Some((best, _)) if (*best as f64) < 0.9 * 3.0 * direct as f64 => {
                found.into_iter().take(3).map(|(_, s)| s).collect()
            }
            _ => Vec::new(),
        }
    }

    /// The tile at `p`.
    pub fn tile(&self, p: Pos) -> Tile {
        self.planner.tile(p)
    }
}
