//! The teaching kitchen's lesson, measured with the motion planner: staging three onions on the
//! middle counter, walking round once and feeding the pot from the counter needs at least 25% fewer
//! steps per soup than carrying onions one at a time. Both step counts are computed from planner
//! costs (each cost is moves + final turn + the interact), not written down.

use bots::{MotionPlanner, NodeId, TaskBot, TaskRole};
use kitchen::{Kitchen, Pos, Tile};

fn kitchen() -> Kitchen {
    let layout = layouts::parse_builtin("teaching_kitchen")
        .expect("teaching_kitchen is embedded")
        .expect("teaching_kitchen parses");
    Kitchen::new(layout).expect("valid kitchen")
}

fn goals(p: &MotionPlanner, features: &[Pos]) -> Vec<NodeId> {
    features.iter().flat_map(|f| p.goals_for(*f)).collect()
}

/// Steps per soup when carrying: three round trips dispenser -> pot -> dispenser, plus the interact
/// that starts cooking. Returns (steps, best dispenser goal, best pot goal).
fn carrying(p: &MotionPlanner, k: &Kitchen) -> (u32, NodeId, NodeId) {
    let mut best: Option<(u32, NodeId, NodeId)> = None;
    for &o in &goals(p, k.positions(Tile::OnionDispenser)) {
        for &g in &goals(p, k.positions(Tile::Pot)) {
            let (Some(there), Some(back)) = (p.plan_cost(o, g), p.plan_cost(g, o)) else {
                continue;
            };
            if best.is_none_or(|(b, _, _)| there + back < b) {
                best = Some((there + back, o, g));
            }
        }
    }
    let (round, o, g) = best.expect("onions and pots are connected");
    (3 * round + 1, o, g)
}

/// Steps per soup when staging on three distinct counters (the best choice over all counters and
/// sides), from the same dispenser and pot goals: place three onions, walk round, take each from its
/// counter into the pot, start cooking, walk back and take the next onion.
fn staging(p: &MotionPlanner, k: &Kitchen, o: NodeId, g: NodeId) -> u32 {
    let c = |a: NodeId, b: NodeId| p.plan_cost(a, b);
    // Every (counter, place-from goal, take-from goal) option.
    let mut options: Vec<(Pos, NodeId, NodeId)> = Vec::new();
    for &x in k.positions(Tile::Counter) {
        let gs: Vec<NodeId> = p.goals_for(x).collect();
        for &a in &gs {
            for &b in &gs {
                options.push((x, a, b));
            }
        }
    }
    let mut best = u32::MAX;
    for &(x1, a1, b1) in &options {
        let Some(s1) = (|| Some(c(o, a1)? + c(a1, o)? + c(b1, g)?))() else {
            continue;
        };
        for &(x2, a2, b2) in &options {
            if x2 == x1 {
                continue;
            }
            let Some(s2) = (|| Some(c(o, a2)? + c(a2, o)? + c(g, b2)? + c(b2, g)?))() else {
                continue;
            };
            if s1 + s2 >= best {
                continue;
            }
            for &(x3, a3, b3) in &options {
                if x3 == x1 || x3 == x2 {
                    continue;
                }
                let Some(s3) = (|| Some(c(o, a3)? + c(a3, b1)? + c(g, b3)? + c(b3, g)?))() else {
                    continue;
                };
                let total = s1 + s2 + s3 + 1 + c(g, o).expect("connected");
                best = best.min(total);
            }
        }
    }
    best
}

#[test]
fn staging_on_the_middle_counter_saves_at_least_a_quarter() {
    let k = kitchen();
    let p = MotionPlanner::with_all_counters(k.layout());
    let (carry, o, g) = carrying(&p, &k);
    let stage = staging(&p, &k, o, g);
    eprintln!("teaching_kitchen: carrying {carry} steps per soup, staging {stage}");
    assert!(
        stage as f64 <= 0.75 * carry as f64,
        "staging needs {stage} steps per soup, carrying {carry}: less than 25% saved"
    );
}

#[test]
fn either_player_can_reach_everything() {
    let k = kitchen();
    assert_eq!(k.num_players(), 2);
    let p = MotionPlanner::new(k.layout(), &[]);
    for start in &k.layout().start_positions {
        let comp = p.component(*start).expect("start on floor");
        for tile in [
            Tile::OnionDispenser,
            Tile::Pot,
            Tile::DishDispenser,
            Tile::Serving,
        ] {
            for f in k.positions(tile) {
                let reach = p
                    .goals_for(*f)
                    .any(|g| p.component(p.pos_facing(g).0) == Some(comp));
                assert!(reach, "player at {start:?} cannot reach {tile:?} at {f:?}");
            }
        }
    }
}

#[test]
fn the_ingredients_expert_knows_the_lesson() {
    let k = kitchen();
    let bot = TaskBot::new(&k, TaskRole::Ingredients, true);
    let stage: Vec<Pos> = bot.map().stage.iter().map(|s| s.counter).collect();
    assert_eq!(stage.len(), 3, "three stage counters, got {stage:?}");
    for c in stage {
        assert_eq!(c.x, 4, "stage counter {c:?} is not on the middle counter");
    }
}
