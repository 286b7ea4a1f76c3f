//! Unit cases for the rules (kitchen-rules.md sections 1 and 6): the reference test suite's engine
//! cases ported as tables where they are alike, plus the edge cases the rules call out (collisions,
//! same-step hand-offs, cooking timing, shaping quirks, potting categories, both dynamics).

use crate::common;

use common::{layout_from_text, reference_kitchen};
use kitchen::json::recipe_from_json;
use kitchen::{
    Action, Direction, Event, Ingredient, Item, Kitchen, Pos, PotStatus, Recipe, RecipeBook, Soup,
    State, StepInfo,
};
use serde_json::json;

/// A kitchen from grid text with one order [onion x3] (value 20, cook time 20).
fn grid_kitchen(grid: &str, old: bool) -> Kitchen {
    let text = format!(
        "{{'grid': '''{grid}''', 'start_all_orders': [{{'ingredients': ['onion', 'onion', 'onion']}}]}}"
    );
    Kitchen::new(layout_from_text("test", &text, old)).unwrap()
}

/// A joint action from letters: N S E W, `.` stay, `I` interact.
fn j(s: &str) -> Vec<Action> {
    s.chars()
        .map(|c| match c {
            'N' => Action::North,
            'S' => Action::South,
            'E' => Action::East,
            'W' => Action::West,
            '.' => Action::Stay,
            'I' => Action::Interact,
            _ => panic!("bad action letter {c}"),
        })
        .collect()
}

/// Plays `plan` (one string per step) and returns the last step's info.
fn play(k: &Kitchen, s: &mut State, plan: &[&str]) -> StepInfo {
    let mut info = StepInfo::default();
    for step in plan {
        k.step(s, &j(step), &mut info);
    }
    info
}

fn soup(ings: &[Ingredient], tick: i32) -> Soup {
    Soup::new(ings, tick)
}

use Ingredient::{Onion as O, Tomato as T};

#[test]
fn recipes_sort_compare_and_count_like_the_reference() {
    let r = |o, t| Recipe::new(o, t);
    let mut all = vec![
        r(1, 2),
        r(0, 3),
        r(2, 1),
        r(1, 0),
        r(0, 1),
        r(3, 0),
        r(1, 1),
        r(0, 2),
        r(2, 0),
    ];
    all.sort();
    assert_eq!(
        all,
        vec![
            r(1, 0),
            r(2, 0),
            r(3, 0),
            r(0, 1),
            r(0, 2),
            r(0, 3),
            r(1, 1),
            r(2, 1),
            r(1, 2)
        ]
    );
    // Equality ignores ingredient order; oo is not ooo.
    let a = recipe_from_json(&json!({"ingredients": ["tomato", "onion", "onion"]}), 3).unwrap();
    let b = recipe_from_json(&json!({"ingredients": ["onion", "onion", "tomato"]}), 3).unwrap();
    assert_eq!(a, b);
    assert_ne!(r(2, 0), r(3, 0));
    // C(n_ing + max, n_ing) - 1 recipes.
    for (max, count) in [(3, 9), (4, 14), (1, 2)] {
        let book = RecipeBook {
            max_ingredients: max,
            values: [[20.0; 6]; 6],
            times: [[20; 6]; 6],
        };
        assert_eq!(book.all_recipes().len(), count, "max {max}");
    }
}

#[test]
fn invalid_recipes_are_rejected_with_the_field() {
    let cases = [
        (
            json!({"ingredients": ["carrot"]}),
            "ingredients[0]: unknown ingredient \"carrot\"",
        ),
        (
            json!({"ingredients": ["onion", "onion", "onion", "onion"]}),
            "ingredients: more than 3 ingredients",
        ),
        (
            json!({"ingredients": []}),
            "ingredients: a recipe needs at least one ingredient",
        ),
        (
            json!("onion"),
            "ingredients: missing list of ingredient names",
        ),
    ];
    for (v, msg) in cases {
        assert_eq!(recipe_from_json(&v, 3).unwrap_err().to_string(), msg, "{v}");
    }
}

#[test]
fn recipe_values_and_times_default_to_20() {
    let Some(k) = reference_kitchen("cramped_room", false) else {
        return;
    };
    let ooo = Recipe::new(3, 0);
    assert_eq!(k.layout().recipes.value(ooo), 20.0);
    assert_eq!(k.layout().recipes.time(ooo), 20);
}

#[test]
fn directions_and_actions_convert_by_index() {
    for (i, d) in Direction::ALL.iter().enumerate() {
        assert_eq!(d.index(), i);
        let (dx, dy) = d.vector();
        assert_eq!(Direction::from_vector(dx as i64, dy as i64), Some(*d));
        assert_eq!(d.opposite().opposite(), *d);
    }
    for (i, a) in Action::ALL.iter().enumerate() {
        assert_eq!(a.index(), i);
        assert_eq!(Action::from_index(i), Some(*a));
        let v = kitchen::action_to_json(*a);
        assert_eq!(kitchen::action_from_json(&v).unwrap(), *a);
    }
    assert_eq!(Action::from_index(6), None);
    assert_eq!(kitchen::action_to_json(Action::Interact), json!("interact"));
    assert_eq!(kitchen::action_to_json(Action::West), json!([-1, 0]));
}

#[test]
fn soup_states_classify_like_the_reference_fixtures() {
    let Some(k) = reference_kitchen("mdp_test", false) else {
        return;
    };
    // (soup, idle, cooking, ready, full); mdp_test cooks 2 ticks per ingredient.
    let cases = [
        (soup(&[], -1), true, false, false, false),
        (soup(&[O, O, T], -1), true, false, false, true),
        (soup(&[O], 1), false, true, false, true),
        (soup(&[T, T], 4), false, false, true, true),
    ];
    for (s, idle, cooking, ready, full) in cases {
        assert_eq!(
            (s.is_idle(), k.is_cooking(&s), k.is_ready(&s), k.is_full(&s)),
            (idle, cooking, ready, full),
            "{s:?}"
        );
    }
    assert_eq!(soup(&[O, T], -1).recipe(), Recipe::new(1, 1));
    assert_eq!(k.cook_time(&soup(&[O, T], -1)), 4);
}

/// cramped_room with a soup in the pot at (2,0) and player 1 below it, facing it.
fn cramped_with_pot(
    ings: &[Ingredient],
    tick: i32,
    held: Option<Item>,
) -> Option<(Kitchen, State)> {
    let k = reference_kitchen("cramped_room", false)?;
    let mut s = k.start_state();
    s.players[0].pos = Pos::new(2, 1);
    s.players[0].facing = Direction::North;
    s.players[0].held = held;
    if !ings.is_empty() {
        s.objects.push(kitchen::Object {
            pos: Pos::new(2, 0),
            item: Item::Soup(soup(ings, tick)),
        });
    }
    Some((k, s))
}

#[test]
fn cooking_starts_on_interact_and_is_ready_cook_time_steps_later() {
    let Some((k, mut s)) = cramped_with_pot(&[O, O, O], -1, None) else {
        return;
    };
    let pot = Pos::new(2, 0);
    // Three idle ingredients do not start by themselves in the new dynamics.
    play(&k, &mut s, &[".."]);
    assert_eq!(k.pot_status(&s, pot), PotStatus::Idle(3));
    let t0 = s.timestep;
    play(&k, &mut s, &["I."]);
    assert_eq!(k.pot_status(&s, pot), PotStatus::Cooking);
    let Some(Item::Soup(sp)) = s.object_at(pot).map(|o| o.item) else {
        panic!()
    };
    assert_eq!(sp.cooking_tick, 1);
    while s.timestep < t0 + 19 {
        play(&k, &mut s, &[".."]);
    }
    assert_eq!(
        k.pot_status(&s, pot),
        PotStatus::Cooking,
        "not ready at t0 + 19"
    );
    play(&k, &mut s, &[".."]);
    assert_eq!(
        k.pot_status(&s, pot),
        PotStatus::Ready,
        "ready at t0 + cook_time"
    );
    // The tick stops at the cook time.
    play(&k, &mut s, &["..", ".."]);
    let Some(Item::Soup(sp)) = s.object_at(pot).map(|o| o.item) else {
        panic!()
    };
    assert_eq!(sp.cooking_tick, 20);
}

#[test]
fn pot_interactions_table() {
    // (pot ingredients, tick, held, expected pot status after one interact, expected held, shaped, events)
    type Case = (
        &'static [Ingredient],
        i32,
        Option<Item>,
        PotStatus,
        Option<&'static str>,
        f64,
        &'static [Event],
    );
    let cases: [Case; 7] = [
        // An ingredient into an empty pot creates the soup; +3 always.
        (
            &[],
            -1,
            Some(Item::Onion),
            PotStatus::Idle(1),
            None,
            3.0,
            &[
                Event::PottingOnion,
                Event::OptimalOnionPotting,
                Event::ViableOnionPotting,
            ],
        ),
        // Full pot: the player keeps the onion, nothing logged.
        (
            &[O, O, O],
            -1,
            Some(Item::Onion),
            PotStatus::Idle(3),
            Some("onion"),
            0.0,
            &[],
        ),
        // A cooking pot takes nothing.
        (
            &[O, O, O],
            5,
            Some(Item::Onion),
            PotStatus::Cooking,
            Some("onion"),
            0.0,
            &[],
        ),
        // A dish on a pot that is not ready does nothing.
        (
            &[O, O, O],
            5,
            Some(Item::Dish),
            PotStatus::Cooking,
            Some("dish"),
            0.0,
            &[],
        ),
        // A dish on a ready pot takes the soup: +5.
        (
            &[O, O, O],
            20,
            Some(Item::Dish),
            PotStatus::Empty,
            Some("soup"),
            5.0,
            &[Event::SoupPickup],
        ),
        // Empty-handed on 1 idle ingredient starts cooking early (then the pot is full).
        (&[O], -1, None, PotStatus::Cooking, None, 0.0, &[]),
        // A tomato where only [onion x3] is ordered: catastrophic (20 reachable before, 0 after).
        (
            &[O],
            -1,
            Some(Item::Tomato),
            PotStatus::Idle(2),
            None,
            3.0,
            &[Event::PottingTomato, Event::CatastrophicTomatoPotting],
        ),
    ];
    for (ings, tick, held, status, held_after, shaped, events) in cases {
        let Some((k, mut s)) = cramped_with_pot(ings, tick, held) else {
            return;
        };
        let info = play(&k, &mut s, &["I."]);
        let what = format!("{ings:?} tick {tick} holding {held:?}");
        assert_eq!(k.pot_status(&s, Pos::new(2, 0)), status, "{what}");
        assert_eq!(s.players[0].held.map(|h| h.name()), held_after, "{what}");
        assert_eq!(info.shaped[0], shaped, "{what}");
        let got: Vec<Event> = info.events[0].iter().collect();
        let mut want = events.to_vec();
        want.sort();
        assert_eq!(got, want, "{what}");
    }
}

#[test]
fn a_second_useless_tomato_is_useless_and_optimal() {
    let Some((k, mut s)) = cramped_with_pot(&[O, T], -1, Some(Item::Tomato)) else {
        return;
    };
    let info = play(&k, &mut s, &["I."]);
    let got: Vec<Event> = info.events[0].iter().collect();
    assert_eq!(
        got,
        vec![
            Event::PottingTomato,
            Event::OptimalTomatoPotting,
            Event::UselessTomatoPotting
        ]
    );
}

#[test]
fn old_dynamics_auto_start_at_three_and_ignore_interact() {
    for (layout, old, status) in [
        // Interact on a 1-onion pot: starts cooking only in the new dynamics.
        ("old_dynamics_cook_test", false, PotStatus::Cooking),
        ("old_dynamics_cook_test", true, PotStatus::Idle(1)),
        // Adding the 3rd onion: starts cooking only in the old dynamics.
        ("old_dynamics_put_test", false, PotStatus::Idle(3)),
        ("old_dynamics_put_test", true, PotStatus::Cooking),
    ] {
        let Some(k) = reference_kitchen(layout, old) else {
            return;
        };
        let mut s = k.start_state();
        play(&k, &mut s, &["I"]);
        assert_eq!(
            k.pot_status(&s, Pos::new(2, 0)),
            status,
            "{layout} old={old}"
        );
    }
}

#[test]
fn old_dynamics_refuse_orders_without_three_ingredients() {
    let Some(path) = common::oracle_path("layouts/mdp_test.layout") else {
        return;
    };
    let text = std::fs::read_to_string(path).unwrap();
    let err = Kitchen::new(layout_from_text("mdp_test", &text, true)).unwrap_err();
    assert!(
        err.to_string()
            .contains("old_dynamics needs every order to have 3 ingredients"),
        "{err}"
    );
}

#[test]
fn start_positions_face_north_holding_nothing() {
    let Some(k) = reference_kitchen("corridor", false) else {
        return;
    };
    let s = k.start_state();
    let got: Vec<(Pos, Direction, Option<Item>)> = s
        .players
        .iter()
        .map(|p| (p.pos, p.facing, p.held))
        .collect();
    assert_eq!(
        got,
        vec![
            (Pos::new(3, 1), Direction::North, None),
            (Pos::new(10, 1), Direction::North, None)
        ]
    );
    assert!(s.objects.is_empty());
    assert_eq!(s.timestep, 0);
}

#[test]
fn fixed_plans_end_where_the_reference_tests_say() {
    // test_one_player_env and test_four_player_env_fixed: plans then STAY until the horizon.
    type Case = (
        &'static str,
        usize,
        &'static [&'static str],
        &'static [((u8, u8), Direction)],
    );
    let cases: [Case; 2] = [
        (
            "cramped_room_single",
            12,
            &[".WWEENEIWNI"],
            &[((2, 1), Direction::North)],
        ),
        (
            "multiplayer_schelling",
            16,
            &[".WW", "..EENNNEINNWWWNIE", ".WINNEEENENIW", "EINNWWWNIES"],
            &[
                ((1, 1), Direction::West),
                ((3, 1), Direction::North),
                ((2, 1), Direction::West),
                ((4, 2), Direction::South),
            ],
        ),
    ];
    for (layout, horizon, plans, want) in cases {
        let Some(k) = reference_kitchen(layout, false) else {
            return;
        };
        assert_eq!(k.num_players(), plans.len());
        let mut s = k.start_state();
        let mut info = StepInfo::default();
        for t in 0..horizon {
            let joint: String = plans
                .iter()
                .map(|p| p.chars().nth(t).unwrap_or('.'))
                .collect();
            k.step(&mut s, &j(&joint), &mut info);
        }
        let got: Vec<((u8, u8), Direction)> = s
            .players
            .iter()
            .map(|p| ((p.pos.x, p.pos.y), p.facing))
            .collect();
        assert_eq!(got, want.to_vec(), "{layout}");
    }
}

/// Three players in a row: 1 at (1,1), 2 at (3,1), 3 at (3,2).
const THREE: &str = "XXXXXX
O1 2 D
X  3 X
XPXXSX";

#[test]
fn collisions_freeze_everyone_but_trains_move() {
    let k = grid_kitchen(THREE, false);
    let start = k.start_state();
    let pos = |s: &State| {
        s.players
            .iter()
            .map(|p| (p.pos.x, p.pos.y))
            .collect::<Vec<_>>()
    };
    // (setup positions, joint, expected positions)
    type Case = (&'static [(u8, u8)], &'static str, &'static [(u8, u8)]);
    let cases: [Case; 6] = [
        // Players 1 and 2 aim at (2,1): nobody moves, not even player 3.
        (&[(1, 1), (3, 1), (3, 2)], "EWE", &[(1, 1), (3, 1), (3, 2)]),
        // Swapping is blocked.
        (&[(1, 1), (2, 1), (3, 2)], "EW.", &[(1, 1), (2, 1), (3, 2)]),
        // Moving into a player who stays is a collision.
        (&[(1, 1), (2, 1), (3, 2)], "E..", &[(1, 1), (2, 1), (3, 2)]),
        // A train: each moves into the cell the next one leaves.
        (&[(1, 1), (2, 1), (3, 2)], "EE.", &[(2, 1), (3, 1), (3, 2)]),
        // Walls turn without moving; the others move.
        (&[(1, 1), (3, 1), (3, 2)], "NNW", &[(1, 1), (3, 1), (2, 2)]),
        // Following a player who moves away is allowed across rows too.
        (&[(1, 1), (3, 1), (3, 2)], "NSW", &[(1, 1), (3, 2), (2, 2)]),
    ];
    for (setup, joint, want) in cases {
        let mut s = start.clone();
        for (p, (x, y)) in s.players.iter_mut().zip(setup.iter()) {
            p.pos = Pos::new(*x, *y);
        }
        play(&k, &mut s, &[joint]);
        assert_eq!(pos(&s), want.to_vec(), "{setup:?} {joint}");
        // Orientations always follow the move actions.
        for (p, c) in s.players.iter().zip(joint.chars()) {
            if let Some(d) = j(&c.to_string())[0].direction() {
                assert_eq!(p.facing, d);
            }
        }
    }
}

/// Two players on either side of a counter at (2,1).
const HANDOFF: &str = "XXXXX
O1X2D
XPXSX";

#[test]
fn a_drop_and_a_pickup_on_one_counter_resolve_in_player_order() {
    let k = grid_kitchen(HANDOFF, false);
    let counter = Pos::new(2, 1);
    // Player 1 drops an onion and player 2 picks it up in the same step.
    let mut s = k.start_state();
    play(&k, &mut s, &["WW", "I.", "E."]);
    assert_eq!(s.players[0].held, Some(Item::Onion));
    let info = play(&k, &mut s, &["II"]);
    assert_eq!(s.players[1].held, Some(Item::Onion));
    assert!(s.object_at(counter).is_none());
    assert!(info.events[0].contains(Event::OnionDrop));
    assert!(info.events[1].contains(Event::OnionPickup));
    // In the other index order the drop happens but not the pickup.
    let mut s = k.start_state();
    play(&k, &mut s, &["WE", ".I", "EW"]);
    assert_eq!(s.players[1].held, Some(Item::Dish));
    play(&k, &mut s, &["II"]);
    assert_eq!(s.players[0].held, None);
    assert_eq!(s.object_at(counter).map(|o| o.item), Some(Item::Dish));
}

/// A pot at (2,1) between the two players.
const SHARED_POT: &str = "XXXXX
O1P2O
XDXSX";

#[test]
fn both_players_use_one_pot_in_one_step() {
    let k = grid_kitchen(SHARED_POT, false);
    let pot = Pos::new(2, 1);
    let fresh = || {
        let mut s = k.start_state();
        s.players[0].facing = Direction::East;
        s.players[1].facing = Direction::West;
        s.objects.push(kitchen::Object {
            pos: pot,
            item: Item::Soup(soup(&[O], -1)),
        });
        s
    };
    // Both add: the pot reaches 3.
    let mut s = fresh();
    s.players[0].held = Some(Item::Onion);
    s.players[1].held = Some(Item::Onion);
    play(&k, &mut s, &["II"]);
    assert_eq!(k.pot_status(&s, pot), PotStatus::Idle(3));
    // Player 1 adds the 3rd, player 2 (empty-handed) starts it in the same step.
    let mut s = fresh();
    s.objects[0].item = Item::Soup(soup(&[O, O], -1));
    s.players[0].held = Some(Item::Onion);
    play(&k, &mut s, &["II"]);
    assert_eq!(k.pot_status(&s, pot), PotStatus::Cooking);
    // A full pot refuses player 2's onion.
    let mut s = fresh();
    s.objects[0].item = Item::Soup(soup(&[O, O], -1));
    s.players[0].held = Some(Item::Onion);
    s.players[1].held = Some(Item::Onion);
    play(&k, &mut s, &["II"]);
    assert_eq!(s.players[1].held, Some(Item::Onion));
}

#[test]
fn dish_pickup_shaping_follows_the_reference_quirks() {
    // cramped_room: dish dispenser at (1,3), below (1,2).
    // (pot ingredients, tick, dish on a counter, shaped for the dish pickup, useful event)
    let cases = [
        (&[O, O][..], -1, false, 3.0, true),
        (&[O, O, O][..], -1, false, 0.0, false), // 3 idle items do not count
        (&[O, O, O][..], 3, false, 3.0, true),   // cooking
        (&[O, O, O][..], 3, true, 0.0, false),   // a dish already lies on a counter
        (&[][..], -1, false, 0.0, false),        // nothing to serve
    ];
    for (ings, tick, dish_on_counter, shaped, useful) in cases {
        let Some((k, mut s)) = cramped_with_pot(ings, tick, None) else {
            return;
        };
        s.players[0].pos = Pos::new(1, 2);
        s.players[0].facing = Direction::South;
        if dish_on_counter {
            s.objects.push(kitchen::Object {
                pos: Pos::new(0, 1),
                item: Item::Dish,
            });
        }
        let info = play(&k, &mut s, &["I."]);
        assert_eq!(s.players[0].held, Some(Item::Dish));
        assert_eq!(info.shaped[0], shaped, "{ings:?} {tick} {dish_on_counter}");
        assert_eq!(info.events[0].contains(Event::UsefulDishPickup), useful);
        assert!(info.events[0].contains(Event::DishPickup));
    }
}

#[test]
fn tomato_dispenser_logs_nothing_and_deliveries_use_order_values() {
    let Some(k) = reference_kitchen("mdp_test", false) else {
        return;
    };
    // mdp_test: T at (0,2) and (4,2); player 1 starts at (1,2).
    let mut s = k.start_state();
    let info = play(&k, &mut s, &["W.", "I."]);
    assert_eq!(s.players[0].held, Some(Item::Tomato));
    assert!(info.events[0].is_empty());
    // Serving at (3,3) from (3,2) facing south: value by order (10/onion, 5/tomato, oot bonus x2).
    for (ings, value) in [
        (&[O, O, T][..], 50.0),
        (&[O, O, O][..], 30.0),
        (&[O][..], 10.0),
        (&[T][..], 0.0),
    ] {
        let mut s = k.start_state();
        s.players[0].pos = Pos::new(3, 2);
        s.players[1].pos = Pos::new(1, 1);
        s.players[0].facing = Direction::South;
        s.players[0].held = Some(Item::Soup(soup(ings, 20)));
        let info = play(&k, &mut s, &["I."]);
        assert_eq!(info.sparse[0], value, "{ings:?}");
        assert_eq!(
            s.players[0].held, None,
            "the soup is removed even when worth 0"
        );
        assert!(info.events[0].contains(Event::SoupDelivery));
    }
}

#[test]
fn an_infinite_order_bonus_gives_an_infinite_reward() {
    let Some(k) = reference_kitchen("tutorial_3", false) else {
        return;
    };
    assert!(k.layout().order_bonus.is_infinite());
    // tutorial_3: serving cells at (6,1) and (6,3); player 2 starts at (4,1).
    let mut s = k.start_state();
    s.players[1].pos = Pos::new(5, 1);
    s.players[1].facing = Direction::East;
    s.players[1].held = Some(Item::Soup(soup(&[O, T, T], 100)));
    let info = play(&k, &mut s, &[".I"]);
    assert_eq!(info.sparse[1], f64::INFINITY);
    let written = kitchen::number_to_json(info.sparse[1]);
    assert_eq!(written, serde_json::Value::from("inf"));
    assert_eq!(kitchen::number_from_json(&written), Some(f64::INFINITY));
}

#[test]
fn legacy_and_partial_state_dicts_are_read() {
    let Some(k) = reference_kitchen("cramped_room", false) else {
        return;
    };
    let v = json!({
        "players": [
            {"position": [1, 2], "orientation": [0, -1], "held_object": null},
            {"position": [3, 1], "orientation": [0, -1], "held_object":
                {"name": "soup", "position": [3, 1], "state": ["onion", 3, 20]}}
        ],
        "objects": [{"name": "soup", "position": [2, 0], "state": ["onion", 2, 0]}],
        "order_list": ["any"],
        "bonus_orders": [],
        "all_orders": [{"ingredients": ["onion", "onion", "onion"]}]
    });
    let s = k.state_from_json(&v).unwrap();
    assert_eq!(s.timestep, 0);
    let Some(Item::Soup(held)) = s.players[1].held else {
        panic!()
    };
    assert!(k.is_ready(&held) && held.len == 3 && held.cooking_tick == 20);
    assert_eq!(k.pot_status(&s, Pos::new(2, 0)), PotStatus::Idle(2));
}

#[test]
fn bad_state_dicts_name_the_field() {
    let Some(k) = reference_kitchen("cramped_room", false) else {
        return;
    };
    let good = k.state_to_json(&k.start_state());
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        f(&mut v);
        k.state_from_json(&v).unwrap_err().to_string()
    };
    type Edit<'a> = &'a dyn Fn(&mut serde_json::Value);
    let cases: [(Edit, &str); 9] = [
        (
            &|v| v["players"][1]["position"] = json!([0, 0]),
            "players[1].position: (0, 0) is Counter, not floor",
        ),
        (
            &|v| v["players"][1]["position"] = json!([9, 1]),
            "players[1].position: expected [x, y] inside the 5x4 grid, got [9,1]",
        ),
        (
            &|v| v["players"][1]["position"] = json!([1, 2]),
            "players[1].position: same cell as players[0]",
        ),
        (
            &|v| v["players"][0]["orientation"] = json!([1, 1]),
            "players[0].orientation: expected one of [0,-1] [0,1] [1,0] [-1,0], got [1,1]",
        ),
        (
            &|v| v["players"][0]["held_object"] = json!({"name": "onion", "position": [3, 1]}),
            "players[0].held_object.position: (3, 1) differs from the holder's (1, 2)",
        ),
        (
            &|v| v["objects"] = json!([{"name": "carrot", "position": [0, 1]}]),
            "objects[0].name: unknown object \"carrot\"",
        ),
        (
            &|v| v["objects"] = json!([{"name": "onion", "position": [2, 0]}]),
            "objects[0].position: a pot holds only soup, not onion",
        ),
        (
            &|v| v["objects"] = json!([{"name": "dish", "position": [1, 1]}]),
            "objects[0].position: (1, 1) is Floor, not a counter or pot",
        ),
        (
            &|v| v["bonus_orders"] = json!([{"ingredients": ["tomato"]}]),
            "bonus_orders: [tomato] is not in all_orders",
        ),
    ];
    for (f, msg) in cases {
        assert_eq!(edit(f), msg);
    }
    let mut v = good.clone();
    v["players"].as_array_mut().unwrap().pop();
    assert_eq!(
        k.state_from_json(&v).unwrap_err().to_string(),
        "players: layout cramped_room has 2 players, the state has 1"
    );
}

#[test]
fn the_potential_test_sequence_delivers_50() {
    let Some(path) = common::oracle_path("oracle/mdp_test__new__potential_test_sequence.json")
    else {
        return;
    };
    let d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let k = reference_kitchen("mdp_test", false).unwrap();
    let mut s = k.start_state();
    let mut info = StepInfo::default();
    let mut last = 0.0;
    for a in d["actions"].as_array().unwrap() {
        k.step(
            &mut s,
            &kitchen::joint_action_from_json(a, 2).unwrap(),
            &mut info,
        );
        last = info.sparse_total(2);
    }
    assert_eq!(last, 50.0, "the final delivery is the oot bonus order");
}
