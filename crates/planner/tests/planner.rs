//! The reference's `planners_test.py` motion-planner cases on `simple_o` (kitchen-rules.md 6), plus
//! structural checks of the planner on the classic kitchens.

use kitchen::{Action, Direction, Kitchen, Layout, Pos};
use planner::MotionPlanner;

/// The reference's `simple_o` layout (its grid; the tests use all counters as goals, as the reference
/// test's `counter_goals = terrain_pos_dict['X']`).
const SIMPLE_O: &str = r#"{
    "grid":  """XXPXX
                X  2X
                X1  O
                XXDSX""",
    "start_bonus_orders": [],
    "start_all_orders" : [{ "ingredients" : ["onion", "onion", "onion"]}],
    "recipe_values" : [20],
    "recipe_times" : [5],
    "rew_shaping_params": None
}"#;

const N: Direction = Direction::North;
const S: Direction = Direction::South;
const E: Direction = Direction::East;
const W: Direction = Direction::West;

fn simple_o() -> (Layout, MotionPlanner) {
    let layout = Layout::parse("test:simple_o", "simple_o", SIMPLE_O).expect("simple_o parses");
    let planner = MotionPlanner::with_all_counters(&layout);
    (layout, planner)
}

fn node(p: &MotionPlanner, x: u8, y: u8, d: Direction) -> planner::NodeId {
    p.node(Pos::new(x, y), d).expect("floor cell")
}

#[test]
fn gridworld_distances_match_the_reference() {
    let (_, p) = simple_o();
    assert_eq!(
        p.gridworld_distance(node(&p, 2, 1, E), node(&p, 1, 1, W)),
        Some(1)
    );
    assert_eq!(
        p.gridworld_distance(node(&p, 2, 1, E), node(&p, 1, 1, N)),
        Some(2)
    );
    assert_eq!(p.pos_distance(Pos::new(2, 1), Pos::new(1, 1)), Some(1));
    assert_eq!(p.pos_distance(Pos::new(1, 1), Pos::new(3, 2)), Some(3));
}

/// `simple_mdp_*` in planners_test.py: plan lengths, and that playing the plan reaches the goal.
#[test]
fn plan_lengths_match_the_reference_and_plans_arrive() {
    let (layout, p) = simple_o();
    let cases = [
        ((1, 1, N), (1, 1, N), 1),
        ((1, 1, N), (1, 1, W), 2),
        ((1, 1, N), (3, 1, N), 4),
        ((2, 1, N), (1, 2, W), 3),
        ((2, 1, N), (1, 2, S), 3),
    ];
    let kitchen = Kitchen::new(layout).expect("kitchen");
    for ((sx, sy, sd), (gx, gy, gd), len) in cases {
        let (start, goal) = (node(&p, sx, sy, sd), node(&p, gx, gy, gd));
        let plan = p.plan(start, goal).expect("valid pair");
        assert_eq!(
            plan.cost(),
            len,
            "plan {:?} -> {:?}: {:?}",
            (sx, sy, sd),
            (gx, gy, gd),
            plan
        );
        assert_eq!(p.plan_cost(start, goal), Some(len as u32));
        assert_eq!(*plan.path.last().unwrap(), p.pos_facing(goal));
        assert_eq!(*plan.actions.last().unwrap(), Action::Interact);
        assert_eq!(p.first_action(start, goal), Some(plan.actions[0]));
        // Play it with the other player out of the way, as the reference test does (dummy at (3,2)).
        let mut state = kitchen.start_state();
        state.players[0].pos = Pos::new(sx, sy);
        state.players[0].facing = sd;
        state.players[1].pos = Pos::new(3, 2);
        state.players[1].facing = N;
        let mut info = kitchen::StepInfo::default();
        for a in &plan.actions {
            kitchen.step(&mut state, &[*a, Action::Stay], &mut info);
        }
        assert_eq!(
            (state.players[0].pos, state.players[0].facing),
            p.pos_facing(goal)
        );
    }
}

#[test]
fn counters_are_goals_only_when_listed() {
    let layout = Layout::parse("test:simple_o", "simple_o", SIMPLE_O).unwrap();
    let none = MotionPlanner::new(&layout, &[]);
    let n = none.node(Pos::new(1, 1), N).unwrap();
    assert!(
        !none.is_valid_goal(n),
        "facing counter (1,0) is not a goal under NO_COUNTERS"
    );
    let pot = none.node(Pos::new(2, 1), N).unwrap();
    assert!(none.is_valid_goal(pot), "facing the pot is a goal");
    let floor = none.node(Pos::new(2, 1), E).unwrap();
    assert!(!none.is_valid_goal(floor), "facing floor is never a goal");
    let one = MotionPlanner::new(&layout, &[Pos::new(1, 0)]);
    assert!(one.is_valid_goal(one.node(Pos::new(1, 1), N).unwrap()));
    assert!(!one.is_valid_goal(one.node(Pos::new(1, 1), W).unwrap()));
}

/// Node order is the reference's: floor cells row-major, times N, S, E, W.
#[test]
fn node_index_is_row_major_cells_times_nsew() {
    let (_, p) = simple_o();
    let cells: Vec<Pos> = [(1, 1), (2, 1), (3, 1), (1, 2), (2, 2), (3, 2)]
        .iter()
        .map(|&(x, y)| Pos::new(x, y))
        .collect();
    assert_eq!(p.cells(), &cells[..]);
    assert_eq!(p.num_nodes(), 24);
    assert_eq!(p.node(Pos::new(2, 1), E), Some(4 + 2));
    assert_eq!(p.pos_facing(13), (Pos::new(1, 2), S));
}

/// On every classic kitchen, plan costs are BFS distances + 1 and every plan is as long as its cost
/// and ends on its goal.
#[test]
fn plans_are_shortest_on_classic_kitchens() {
    for name in [
        "cramped_room",
        "asymmetric_advantages",
        "coordination_ring",
        "forced_coordination",
        "counter_circuit_o_1order",
    ] {
        let layout = layouts::parse_builtin(name)
            .expect("builtin")
            .expect("parses");
        let p = MotionPlanner::new(&layout, &[]);
        for s in 0..p.num_nodes() as u16 {
            for g in 0..p.num_nodes() as u16 {
                let Some(cost) = p.plan_cost(s, g) else {
                    continue;
                };
                let plan = p.plan(s, g).unwrap();
                assert_eq!(plan.cost() as u32, cost, "{name}: {s} -> {g}");
                assert_eq!(*plan.path.last().unwrap(), p.pos_facing(g));
            }
        }
    }
}

/// The precomputed goal list answers exactly as `min_cost_to_feature` from every start node, for
/// each feature kind, greedy's fallback list (dispensers and pots, duplicates and all) and lists
/// with floor cells and cells off the grid, with and without counter goals.
#[test]
fn precomputed_feature_goals_answer_as_min_cost_to_feature() {
    use kitchen::Tile;
    for name in [
        "cramped_room",
        "asymmetric_advantages",
        "coordination_ring",
        "forced_coordination",
        "counter_circuit_o_1order",
    ] {
        let layout = layouts::parse_builtin(name)
            .expect("builtin")
            .expect("parses");
        let kitchen = Kitchen::new(layout.clone()).expect("kitchen");
        let mut lists: Vec<Vec<Pos>> = [
            Tile::OnionDispenser,
            Tile::TomatoDispenser,
            Tile::DishDispenser,
            Tile::Serving,
            Tile::Pot,
            Tile::Counter,
            Tile::Floor,
        ]
        .iter()
        .map(|t| kitchen.positions(*t).to_vec())
        .collect();
        let fallback: Vec<Pos> = [0, 1, 4, 2]
            .iter()
            .flat_map(|i| lists[*i].clone())
            .collect();
        let mut twice = fallback.clone();
        twice.extend(fallback.iter().rev());
        twice.push(Pos::new(200, 200));
        lists.push(fallback);
        lists.push(twice);
        for p in [
            MotionPlanner::new(&layout, &[]),
            MotionPlanner::with_all_counters(&layout),
        ] {
            for features in &lists {
                let goals = p.feature_goals(features);
                for s in 0..p.num_nodes() as u16 {
                    assert_eq!(
                        p.min_cost_to_goals(s, &goals),
                        p.min_cost_to_feature(s, features),
                        "{name}: start {s}, features {features:?}"
                    );
                }
            }
        }
    }
}

/// The first-action table and the per-component goal lists answer as the plans and the goal filter
/// they stand for: from every start node to every node (valid goal or not), and for every tile of
/// the grid and a cell off it, with and without counter goals, on the five classic kitchens.
#[test]
fn tables_answer_as_the_plans_and_the_goal_filter() {
    for name in [
        "cramped_room",
        "asymmetric_advantages",
        "coordination_ring",
        "forced_coordination",
        "counter_circuit_o_1order",
    ] {
        let layout = layouts::parse_builtin(name)
            .expect("builtin")
            .expect("parses");
        let mut features: Vec<Pos> = (0..layout.height)
            .flat_map(|y| (0..layout.width).map(move |x| Pos::new(x as u8, y as u8)))
            .collect();
        features.push(Pos::new(200, 3));
        for p in [
            MotionPlanner::new(&layout, &[]),
            MotionPlanner::with_all_counters(&layout),
        ] {
            let n = p.num_nodes() as u16;
            for s in 0..n {
                for g in 0..n {
                    let planned = p.plan(s, g).map(|plan| plan.actions[0]);
                    assert_eq!(p.first_action(s, g), planned, "{name}: {s} -> {g}");
                }
                for &f in &features {
                    let filtered: Vec<_> =
                        p.goals_for(f).filter(|g| p.is_valid_pair(s, *g)).collect();
                    assert_eq!(
                        p.reachable_goals(s, f),
                        filtered,
                        "{name}: start {s}, {f:?}"
                    );
                }
            }
        }
    }
}

/// `best_goal` (which reads the start's row of distances once) answers as the lowest `plan_cost`,
/// first in list order on ties, for goal lists with invalid goals, unreachable goals and
/// duplicates; `component_of` a node is its cell's component.
#[test]
fn best_goal_is_the_first_lowest_plan_cost() {
    for name in layouts::builtin_names() {
        let layout = layouts::parse_builtin(name)
            .expect("builtin")
            .expect("parses");
        for p in [
            MotionPlanner::new(&layout, &[]),
            MotionPlanner::with_all_counters(&layout),
        ] {
            let n = p.num_nodes() as u16;
            // Lists of every node, and windows of a few (the lengths greedy asks about).
            let mut lists: Vec<Vec<u16>> = vec![(0..n).collect(), (0..n).rev().collect()];
            for w in 1..5u16 {
                for at in (0..n).step_by(3) {
                    lists.push((at..(at + w).min(n)).chain([at]).collect());
                }
            }
            for s in 0..n {
                let (pos, _) = p.pos_facing(s);
                assert_eq!(Some(p.component_of(s)), p.component(pos), "{name}: {s}");
                for goals in &lists {
                    let mut want: Option<(u16, u32)> = None;
                    for &g in goals {
                        if let Some(c) = p.plan_cost(s, g) {
                            if want.is_none_or(|(_, b)| c < b) {
                                want = Some((g, c));
                            }
                        }
                    }
                    assert_eq!(p.best_goal(s, goals), want, "{name}: {s} over {goals:?}");
                }
            }
        }
    }
}
