//! No robot deadlocks against a person in a one-tile passage.
//!
//! Every scripted robot meets a scripted "human" who walks into a one-tile passage from the other
//! side and never yields: each step it takes its shortest-path move (other players ignored) towards
//! the next cell of its route, which lies beyond the robot. The two must get past each other within
//! a bounded number of steps, and the robot must go on doing its job afterwards (a role event of its
//! own later in the game). A second table puts a "stubborn human" who stands still in the passage
//! forever in the robot's way: the robot may wait, but must not keep pressing into them or shuttle
//! back and forth.
//!
//! The task bots plan round other players, so on the ring layouts they often take the other way
//! round and never meet the human; the test checks that every robot really meets the human (the
//! robot stopped them at least once, or pressed into them) in at least one case, so it cannot pass
//! vacuously.

use bots::{Agent, AgentRng};
use kitchen::{
    Action, Direction, Event, Ingredient, Item, Kitchen, Object, Pos, Soup, State, Tile,
};
use rand::SeedableRng;

/// The human's seat (as in the study); the robot sits in the other one.
const HUMAN: usize = 0;
/// The robot's seat.
const ROBOT: usize = 1;
/// Steps per game.
const HORIZON: usize = 400;
/// Seeds per case (the robots' random choices differ between seeds).
const SEEDS: u64 = 4;

fn kitchen(name: &str) -> Kitchen {
    let layout = layouts::parse_builtin(name)
        .expect("builtin layout")
        .expect("layout parses");
    Kitchen::new(layout).expect("valid kitchen")
}

/// Floor distances to `target`, ignoring players (`u16::MAX` off the floor).
fn distances(k: &Kitchen, target: Pos) -> Vec<Vec<u16>> {
    let (w, h) = (k.width(), k.height());
    let mut d = vec![vec![u16::MAX; w]; h];
    let mut queue = std::collections::VecDeque::from([target]);
    d[target.y as usize][target.x as usize] = 0;
    while let Some(c) = queue.pop_front() {
        for dir in Direction::ALL {
            let n = c.step(dir);
            if k.tile(n) == Tile::Floor && d[n.y as usize][n.x as usize] == u16::MAX {
                d[n.y as usize][n.x as usize] = d[c.y as usize][c.x as usize] + 1;
                queue.push_back(n);
            }
        }
    }
    d
}

/// A person who walks a route and never yields: each step the first move (N, S, E, W order) that
/// brings it closer to the next route cell, whoever stands there; STAY at the end of the route.
struct PressingHuman {
    route: Vec<Pos>,
    fields: Vec<Vec<Vec<u16>>>,
    next: usize,
}

impl PressingHuman {
    fn new(k: &Kitchen, route: &[Pos]) -> PressingHuman {
        PressingHuman {
            route: route.to_vec(),
            fields: route.iter().map(|p| distances(k, *p)).collect(),
            next: 0,
        }
    }
}

impl Agent for PressingHuman {
    fn act(&mut self, k: &Kitchen, state: &State, me: usize, _rng: &mut AgentRng) -> Action {
        let pos = state.players[me].pos;
        while self.next < self.route.len() && pos == self.route[self.next] {
            self.next += 1;
        }
        let Some(field) = self.fields.get(self.next) else {
            return Action::Stay;
        };
        let here = field[pos.y as usize][pos.x as usize];
        for d in Direction::ALL {
            let n = pos.step(d);
            if k.tile(n) == Tile::Floor && field[n.y as usize][n.x as usize] < here {
                return Action::from_direction(d);
            }
        }
        Action::Stay
    }

    fn reset(&mut self) {
        self.next = 0;
    }
}

/// A person who stands still forever.
struct StubbornHuman;

impl Agent for StubbornHuman {
    fn act(&mut self, _k: &Kitchen, _s: &State, _me: usize, _rng: &mut AgentRng) -> Action {
        Action::Stay
    }
}

/// Every robot that plans its moves (`random` and `stay` do not: they neither press on purpose nor
/// back off).
const ROBOTS: [&str; 6] = [
    "greedy",
    "ingredients",
    "delivery",
    "expert-ingredients",
    "expert-delivery",
    "expert",
];

/// One meeting in a passage.
struct Case {
    layout: &'static str,
    robot: &'static str,
    /// Robot start cell, facing and held item.
    robot_at: (u8, u8),
    robot_facing: Direction,
    robot_held: Option<Item>,
    /// Human start cell (facing the robot's side).
    human_at: (u8, u8),
    human_facing: Direction,
    /// The human's route; its last cell is beyond the robot.
    route: &'static [(u8, u8)],
    /// A pot holding a cooking three-onion soup at the start, if any.
    cooking_pot: Option<(u8, u8)>,
    /// An event the robot must still produce after the two got past each other.
    then: Event,
}

const fn p(x: u8, y: u8) -> (u8, u8) {
    (x, y)
}

fn dish() -> Option<Item> {
    Some(Item::Dish)
}

/// The pressing cases. On teaching_kitchen the two sides meet only through the bottom row, whose
/// cell (4, 6) under the middle counter is the one-tile passage; coordination_ring and
/// counter_circuit are rings of one-tile corridors. forced_coordination and asymmetric_advantages
/// have no passage the two players share; cramped_room has no one-tile passage.
fn pressing_cases() -> Vec<Case> {
    use Direction::*;
    let mut cases = Vec::new();
    // teaching_kitchen: robots heading west (onions) from the pot side, human heading east (just
    // turned round, so the robot does not see them coming and both step into the passage).
    for robot in ["greedy", "ingredients", "expert-ingredients", "expert"] {
        cases.push(Case {
            layout: "teaching_kitchen",
            robot,
            robot_at: p(5, 6),
            robot_facing: West,
            robot_held: None,
            human_at: p(3, 6),
            human_facing: West,
            route: &[(6, 6), (6, 3)],
            cooking_pot: None,
            then: if robot == "greedy" || robot == "expert" {
                Event::SoupDelivery
            } else {
                Event::PottingOnion
            },
        });
    }
    // teaching_kitchen: robots carrying a dish east to a cooking pot, human heading west.
    for robot in ["greedy", "delivery", "expert-delivery", "expert"] {
        cases.push(Case {
            layout: "teaching_kitchen",
            robot,
            robot_at: p(2, 6),
            robot_facing: East,
            robot_held: dish(),
            human_at: p(6, 6),
            human_facing: West,
            route: &[(2, 6), (2, 3)],
            cooking_pot: Some(p(8, 1)),
            then: Event::SoupDelivery,
        });
    }
    // teaching_kitchen: robots carrying an onion east to the pots, human heading west.
    for robot in ["greedy", "ingredients", "expert-ingredients", "expert"] {
        cases.push(Case {
            layout: "teaching_kitchen",
            robot,
            robot_at: p(2, 6),
            robot_facing: East,
            robot_held: Some(Item::Onion),
            human_at: p(6, 6),
            human_facing: West,
            route: &[(2, 6), (2, 3)],
            cooking_pot: None,
            then: Event::PottingOnion,
        });
    }
    // counter_circuit: the west corridor, robot from the top going to the onions below.
    for robot in ["greedy", "ingredients", "expert-ingredients", "expert"] {
        cases.push(Case {
            layout: "counter_circuit_o_1order",
            robot,
            robot_at: p(1, 1),
            robot_facing: South,
            robot_held: None,
            human_at: p(3, 3),
            human_facing: West,
            route: &[(1, 3), (1, 1), (2, 1)],
            cooking_pot: None,
            then: if robot == "greedy" || robot == "expert" {
                Event::SoupDelivery
            } else {
                Event::PottingOnion
            },
        });
    }
    // counter_circuit: robot with a dish going up the west corridor to the pots.
    for robot in ["greedy", "delivery", "expert-delivery", "expert"] {
        cases.push(Case {
            layout: "counter_circuit_o_1order",
            robot,
            robot_at: p(2, 3),
            robot_facing: West,
            robot_held: dish(),
            human_at: p(2, 1),
            human_facing: West,
            route: &[(1, 1), (1, 3), (3, 3)],
            cooking_pot: Some(p(3, 0)),
            then: Event::SoupDelivery,
        });
    }
    // coordination_ring: robot with a dish from the onion corner to the pots along the west side.
    for robot in ["greedy", "delivery", "expert-delivery", "expert"] {
        cases.push(Case {
            layout: "coordination_ring",
            robot,
            robot_at: p(1, 2),
            robot_facing: North,
            robot_held: dish(),
            human_at: p(2, 1),
            human_facing: West,
            route: &[(1, 1), (1, 3), (3, 3)],
            cooking_pot: Some(p(3, 0)),
            then: Event::SoupDelivery,
        });
    }
    cases
}

/// Moves the human of a pressing case into the passage cell next to its start, facing the robot's
/// side, where a stubborn human stands.
fn stubborn_spot(c: &mut Case) {
    let (cell, facing) = match (c.layout, c.human_at) {
        ("teaching_kitchen", (3, 6)) => (p(4, 6), Direction::East),
        ("teaching_kitchen", _) => (p(4, 6), Direction::West),
        ("counter_circuit_o_1order", (3, 3)) => (p(1, 2), Direction::North),
        ("counter_circuit_o_1order", _) => (p(1, 2), Direction::South),
        _ => (p(1, 1), Direction::South),
    };
    c.human_at = cell;
    c.human_facing = facing;
}

fn start(k: &Kitchen, c: &Case) -> State {
    let mut s = k.start_state();
    let (rx, ry) = c.robot_at;
    let (hx, hy) = c.human_at;
    s.players[ROBOT].pos = Pos::new(rx, ry);
    s.players[ROBOT].facing = c.robot_facing;
    s.players[ROBOT].held = c.robot_held;
    s.players[HUMAN].pos = Pos::new(hx, hy);
    s.players[HUMAN].facing = c.human_facing;
    s.players[HUMAN].held = None;
    if let Some((x, y)) = c.cooking_pot {
        let soup = Soup::new(&[Ingredient::Onion; 3], 0);
        s.objects.push(Object {
            pos: Pos::new(x, y),
            item: Item::Soup(soup),
        });
    }
    s
}

/// Whether `a` taken at `from` moves into `to`.
fn moves_into(a: Action, from: Pos, to: Pos) -> bool {
    a.direction().is_some_and(|d| from.step(d) == to)
}

fn seats(human: Box<dyn Agent>, robot: Box<dyn Agent>) -> Vec<Box<dyn Agent>> {
    let mut v: Vec<Option<Box<dyn Agent>>> = vec![None, None];
    v[HUMAN] = Some(human);
    v[ROBOT] = Some(robot);
    v.into_iter().map(|a| a.expect("both seats")).collect()
}

#[test]
fn robots_get_past_a_pressing_human() {
    let mut failures = Vec::new();
    let mut met_robots = std::collections::BTreeSet::new();
    for c in pressing_cases() {
        let k = kitchen(c.layout);
        let route: Vec<Pos> = c.route.iter().map(|(x, y)| Pos::new(*x, *y)).collect();
        let goal = *route.last().expect("route");
        // The human's shortest route if nobody were in the way, plus a bounded allowance.
        let mut free_len = 0usize;
        let mut at = Pos::new(c.human_at.0, c.human_at.1);
        for r in &route {
            free_len += distances(&k, *r)[at.y as usize][at.x as usize] as usize;
            at = *r;
        }
        let bound = free_len + 15;
        for seed in 0..SEEDS {
            let robot = bots::build(c.robot, &k).expect("robot builds");
            let mut agents = seats(Box::new(PressingHuman::new(&k, &route)), robot);
            let mut rng = AgentRng::seed_from_u64(seed);
            let (mut met, mut arrived, mut done_after) = (false, None, false);
            bots::run_episode(
                &k,
                &mut agents,
                start(&k, &c),
                HORIZON,
                &mut rng,
                |t, before, joint, info, after| {
                    let (h, r) = (before.players[HUMAN].pos, before.players[ROBOT].pos);
                    // The human wanted to move onto floor and did not: only the robot stops them.
                    let blocked = joint[HUMAN]
                        .direction()
                        .is_some_and(|d| k.tile(h.step(d)) == Tile::Floor)
                        && after.players[HUMAN].pos == h;
                    met |= blocked || moves_into(joint[ROBOT], r, h);
                    if arrived.is_none() && after.players[HUMAN].pos == goal {
                        arrived = Some(t + 1);
                    }
                    if arrived.is_some() && info.events[ROBOT].contains(c.then) {
                        done_after = true;
                    }
                },
            );
            let name = format!("{} {} seed {seed}", c.layout, c.robot);
            if met {
                met_robots.insert(c.robot);
            }
            eprintln!("{name}: met {met}, human arrived at step {arrived:?}");
            if arrived.is_none_or(|t| t > bound) {
                failures.push(format!(
                    "{name}: human reached {goal:?} at step {arrived:?}, bound {bound}"
                ));
            } else if !done_after {
                failures.push(format!(
                    "{name}: robot produced no {} after they passed (step {arrived:?})",
                    c.then.name()
                ));
            }
        }
    }
    for robot in ROBOTS {
        if !met_robots.contains(robot) {
            failures.push(format!("{robot}: never met the human (no case tests it)"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// A stubborn human stands in the passage the robot needs. Over the game the robot may press into
/// them on at most one step in ten, and may step away and straight back to a cell next to them
/// (A, B, A with A next to the human: shuttling in front of them) on at most one step in twenty: it
/// waits, retries now and then, or does other work.
#[test]
fn robots_do_not_press_or_shuttle_against_a_stubborn_human() {
    let failures = stubborn_failures(pressing_cases());
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The control: the reference's greedy (no back-off) does press into a stubborn human on the
/// teaching kitchen, so the criterion above can fail.
#[test]
fn reference_greedy_presses_against_a_stubborn_human() {
    let cases = pressing_cases()
        .into_iter()
        .filter(|c| c.layout == "teaching_kitchen" && c.robot == "greedy")
        .map(|c| Case {
            robot: "greedy:backoff=false",
            ..c
        })
        .collect::<Vec<_>>();
    let n = cases.len() * SEEDS as usize;
    let failures = stubborn_failures(cases);
    assert_eq!(failures.len(), n, "{failures:?}");
}

/// The stubborn-human criterion over `cases`: one line per case and seed that breaks it.
fn stubborn_failures(cases: Vec<Case>) -> Vec<String> {
    let mut failures = Vec::new();
    for mut c in cases {
        stubborn_spot(&mut c);
        let k = kitchen(c.layout);
        for seed in 0..SEEDS {
            let robot = bots::build(c.robot, &k).expect("robot builds");
            let mut agents = seats(Box::new(StubbornHuman), robot);
            let mut rng = AgentRng::seed_from_u64(seed);
            let (mut pressed, mut shuttled) = (0usize, 0usize);
            let mut two_ago: Option<Pos> = None;
            let mut shuttle_at = Vec::new();
            bots::run_episode(
                &k,
                &mut agents,
                start(&k, &c),
                HORIZON,
                &mut rng,
                |t, before, joint, _, after| {
                    let (h, r) = (before.players[HUMAN].pos, before.players[ROBOT].pos);
                    pressed += usize::from(moves_into(joint[ROBOT], r, h));
                    let now = after.players[ROBOT].pos;
                    let facing_them = h.x.abs_diff(now.x) + h.y.abs_diff(now.y) == 1;
                    if now != r && two_ago == Some(now) && facing_them {
                        shuttled += 1;
                        if shuttle_at.len() < 6 {
                            shuttle_at.push(t);
                        }
                    }
                    two_ago = (now != r).then_some(r);
                },
            );
            let name = format!("{} {} seed {seed}", c.layout, c.robot);
            if pressed * 10 > HORIZON || shuttled * 20 > HORIZON {
                failures.push(format!(
                    "{name}: pressed into the human on {pressed} steps, shuttled on {shuttled} of {HORIZON} (first at steps {shuttle_at:?})"
                ));
            }
        }
    }
    failures
}
