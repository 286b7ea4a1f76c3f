//! Layout parsing: every reference layout loads with the right size and settings, every error path
//! names the right place, and no input makes the parser panic.

use kitchen::layout::LayoutError;
use kitchen::{Layout, Pos, Recipe, Tile};
use proptest::prelude::*;

/// (name, width, height) of all 49 reference layouts, from kitchen-rules.md 2.2.
const REFERENCE_SIZES: [(&str, usize, usize); 49] = [
    ("asymmetric_advantages", 9, 5),
    ("asymmetric_advantages_tomato", 9, 5),
    ("bonus_order_test", 5, 4),
    ("bottleneck", 7, 5),
    ("centre_objects", 7, 7),
    ("centre_pots", 7, 5),
    ("coordination_ring", 5, 5),
    ("corridor", 14, 9),
    ("counter_circuit", 9, 5),
    ("counter_circuit_o_1order", 8, 5),
    ("cramped_corridor", 9, 5),
    ("cramped_room", 5, 4),
    ("cramped_room_o_3orders", 5, 4),
    ("cramped_room_single", 5, 4),
    ("cramped_room_tomato", 5, 4),
    ("five_by_five", 5, 5),
    ("forced_coordination", 5, 5),
    ("forced_coordination_tomato", 5, 5),
    ("inverse_marshmallow_experiment", 13, 5),
    ("large_room", 7, 7),
    ("long_cook_time", 13, 7),
    ("m_shaped_s", 5, 4),
    ("marshmallow_experiment", 13, 5),
    ("marshmallow_experiment_coordination", 13, 5),
    ("mdp_test", 5, 4),
    ("multiplayer_schelling", 7, 7),
    ("old_dynamics_cook_test", 5, 4),
    ("old_dynamics_put_test", 5, 4),
    ("pipeline", 9, 7),
    ("random0", 5, 5),
    ("random3", 8, 5),
    ("scenario1_s", 7, 5),
    ("scenario2", 10, 4),
    ("scenario2_s", 7, 4),
    ("scenario3", 10, 6),
    ("scenario4", 10, 6),
    ("schelling", 7, 7),
    ("schelling_s", 5, 5),
    ("simple_o", 5, 4),
    ("simple_o_t", 5, 4),
    ("simple_tomato", 5, 4),
    ("small_corridor", 13, 5),
    ("soup_coordination", 11, 5),
    ("tutorial_0", 7, 5),
    ("tutorial_1", 7, 5),
    ("tutorial_2", 7, 5),
    ("tutorial_3", 7, 5),
    ("unident", 11, 5),
    ("you_shall_not_pass", 13, 4),
];

fn reference_layout(name: &str) -> Option<Layout> {
    let dir = testdata::reference("overcooked_ai/layouts")?;
    let path = dir.join(format!("{name}.layout"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Some(Layout::parse(&path.display().to_string(), name, &text).unwrap_or_else(|e| panic!("{e}")))
}

const O: Recipe = Recipe::new(1, 0);
const OO: Recipe = Recipe::new(2, 0);
const OOO: Recipe = Recipe::new(3, 0);
const T: Recipe = Recipe::new(0, 1);
const TTT: Recipe = Recipe::new(0, 3);
const OT: Recipe = Recipe::new(1, 1);
const OOT: Recipe = Recipe::new(2, 1);
const OTT: Recipe = Recipe::new(1, 2);

#[test]
fn all_reference_layouts_load_with_their_sizes() {
    let Some(dir) = testdata::reference("overcooked_ai/layouts") else {
        return;
    };
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            e.ok()?
                .file_name()
                .to_str()?
                .strip_suffix(".layout")
                .map(String::from)
        })
        .collect();
    on_disk.sort();
    let listed: Vec<&str> = REFERENCE_SIZES.iter().map(|(n, _, _)| *n).collect();
    assert_eq!(
        on_disk, listed,
        "the reference directory holds exactly the 49 listed layouts"
    );
    for (name, w, h) in REFERENCE_SIZES {
        let l = reference_layout(name).unwrap();
        assert_eq!((l.width, l.height), (w, h), "{name}");
        assert_eq!(l.tiles.len(), w * h, "{name}");
        let players = match name {
            "cramped_room_single" | "old_dynamics_cook_test" | "old_dynamics_put_test" => 1,
            "multiplayer_schelling" => 4,
            _ => 2,
        };
        assert_eq!(l.start_positions.len(), players, "{name}");
        for p in &l.start_positions {
            assert_eq!(l.tile(*p), Tile::Floor, "{name}: start cells are floor");
        }
        assert!(l.warnings.is_empty(), "{name}: {:?}", l.warnings);
        assert!(
            !l.old_dynamics,
            "{name}: no reference layout sets old_dynamics"
        );
        // The grid round-trips through grid_string (digits included).
        let again = Layout::parse(
            "x",
            name,
            &format!(
                "{{'grid': '''{}''', 'start_all_orders': []}}",
                l.grid_string()
            ),
        )
        .unwrap();
        assert_eq!(
            (again.tiles, again.start_positions),
            (l.tiles.clone(), l.start_positions.clone()),
            "{name}"
        );
    }
}

#[test]
fn resolved_values_of_reference_layouts() {
    let Some(mdp_test) = reference_layout("mdp_test") else {
        return;
    };
    assert_eq!(
        mdp_test.all_orders,
        vec![O, OOO, OOT],
        "sorted in recipe order"
    );
    assert_eq!(mdp_test.bonus_orders, vec![OOT]);
    assert_eq!(mdp_test.order_bonus, 2.0);
    assert_eq!(
        (mdp_test.recipes.value(OOT), mdp_test.recipes.time(OOT)),
        (25.0, 6)
    );
    assert_eq!(
        (mdp_test.recipes.value(O), mdp_test.recipes.time(O)),
        (10.0, 2)
    );
    assert_eq!(
        mdp_test.start_positions,
        vec![Pos::new(1, 2), Pos::new(3, 1)]
    );
    assert_eq!(mdp_test.tile(Pos::new(0, 2)), Tile::TomatoDispenser);

    let tutorial_3 = reference_layout("tutorial_3").unwrap();
    assert_eq!(tutorial_3.order_bonus, f64::INFINITY);
    assert!(tutorial_3.all_orders.is_empty(), "empty means every recipe");
    assert_eq!(tutorial_3.bonus_orders, vec![OTT]);

    let cc = reference_layout("counter_circuit").unwrap();
    assert_eq!((cc.recipes.value(O), cc.recipes.time(O)), (21.0, 15));
    assert_eq!((cc.recipes.value(T), cc.recipes.time(T)), (13.0, 7));
    assert_eq!((cc.recipes.value(OTT), cc.recipes.time(OTT)), (47.0, 29));
    assert_eq!(cc.all_orders, vec![OT, OOT, OTT]);
    assert_eq!(cc.bonus_orders, vec![OT]);

    let crt = reference_layout("cramped_room_tomato").unwrap();
    assert_eq!((crt.recipes.value(OOO), crt.recipes.time(OOO)), (45.0, 30));
    assert_eq!((crt.recipes.value(TTT), crt.recipes.time(TTT)), (30.0, 30));
    assert_eq!((crt.recipes.value(OT), crt.recipes.time(OT)), (25.0, 20));
    assert_eq!(crt.tile(Pos::new(4, 1)), Tile::TomatoDispenser);

    for name in [
        "cramped_room",
        "asymmetric_advantages",
        "coordination_ring",
        "forced_coordination",
        "counter_circuit_o_1order",
    ] {
        let l = reference_layout(name).unwrap();
        assert_eq!(l.all_orders, vec![OOO], "{name}");
        assert!(l.bonus_orders.is_empty(), "{name}");
        for r in l.recipes.all_recipes() {
            assert_eq!(
                (l.recipes.value(r), l.recipes.time(r)),
                (20.0, 20),
                "{name} {r:?}"
            );
        }
        assert_eq!(l.shaping, kitchen::Shaping::default(), "{name}");
        assert!(l.start_state.is_none());
    }

    // recipe_values / recipe_times pair with start_all_orders in file order; unlisted recipes get 20.
    let lct = reference_layout("long_cook_time").unwrap();
    for r in [O, OO, OOO] {
        assert_eq!((lct.recipes.value(r), lct.recipes.time(r)), (10.0, 100));
    }
    assert_eq!((lct.recipes.value(T), lct.recipes.time(T)), (20.0, 20));
    let sot = reference_layout("simple_o_t").unwrap();
    assert_eq!(
        (sot.recipes.value(OOO), sot.recipes.value(TTT)),
        (20.0, 15.0)
    );
    assert_eq!((sot.recipes.time(OOO), sot.recipes.time(TTT)), (5, 5));

    let t1 = reference_layout("tutorial_1").unwrap();
    let s = t1.start_state.as_ref().unwrap();
    assert_eq!(s["players"][0]["position"], serde_json::json!([4, 3]));
    assert_eq!(s["objects"][0]["_ingredients"].as_array().unwrap().len(), 2);
    assert_eq!(s["players"][0]["held_object"], serde_json::Value::Null);

    assert!(mdp_test
        .clone()
        .with_old_dynamics(true)
        .unwrap_err()
        .to_string()
        .contains("exactly 3 ingredients, but order ['onion'] has 1"));
    let cramped = reference_layout("cramped_room").unwrap();
    assert!(
        cramped
            .clone()
            .with_old_dynamics(true)
            .unwrap()
            .old_dynamics
    );
    assert!(
        !cramped
            .with_old_dynamics(true)
            .unwrap()
            .with_old_dynamics(false)
            .unwrap()
            .old_dynamics
    );
}

/// A valid layout whose line numbers the error table relies on: the grid is on lines 2-5, starting at
/// column 16; `EXTRA` goes on line 6.
fn layout_with(grid: &str, extra: &str) -> String {
    format!("{{\n    \"grid\": \"\"\"{grid}\"\"\",\n{extra}\n}}")
}

const GRID: &str = "XXPXX\n               O  2O\n               X1  X\n               XDXSX";
const ORDERS: &str =
    "\"start_all_orders\": [{\"ingredients\": [\"onion\", \"onion\", \"onion\"]}],";

fn parse_err(text: &str) -> LayoutError {
    match Layout::parse("layouts/t.layout", "t", text) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(e) => e,
    }
}

fn extra(lines: &str) -> String {
    layout_with(GRID, &format!("{ORDERS}\n{lines}"))
}

#[test]
fn the_test_layout_itself_is_valid() {
    let l = Layout::parse("layouts/t.layout", "t", &extra("")).unwrap();
    assert_eq!(l.start_positions, vec![Pos::new(1, 2), Pos::new(3, 1)]);
    assert_eq!(l.grid_string(), "XXPXX\nO  2O\nX1  X\nXDXSX");
}

#[test]
fn grid_errors_name_the_cell() {
    let pad = "\n               ";
    let g = |rows: &[&str]| layout_with(&rows.join(pad), ORDERS);
    let cases: Vec<(String, &str)> = vec![
        // The reference's test_constructor_invalid_inputs, as layout files.
        (g(&["X", "X", "X"]), "t.layout:2:13: grid is 1x3; a kitchen needs at least 3x3"),
        (g(&["XXX"]), "t.layout:2:13: grid is 3x1"),
        (g(&["XOSX", "P  D", " 21 "]), "t.layout:4:17: grid row 3 has 2 cells, expected 4"),
        (g(&["XXPXX", "1  2O", "X   X", "XDXSX"]), "t.layout:3:16: grid cell (x=0, y=1) on the left border is '1'"),
        (g(&["XXPXX", "O  2XX", "X1 3 X", "XDXSXX"]), "t.layout:3:16: grid row 2 has 6 cells, expected 5"),
        (g(&["XXPXX", "O  3O", "X1  X", "XDXSX"]), "t.layout:3:19: player digits must be exactly 1..2, each once; found 3, 1 (this '3' is out of range)"),
        (g(&["XXPXX", "O  1O", "X1  X", "XDXSX"]), "t.layout:4:17: player digits must be exactly 1..2, each once; found 1, 1 (this '1' is a repeat)"),
        (g(&["XBPXX", "O  2O", "X1  X", "XDXSX"]), "t.layout:2:17: grid cell (x=1, y=0) on the top border is 'B'"),
        // Other grid rules.
        (g(&["XXPXX", "O B2O", "X1  X", "XDXSX"]), "t.layout:3:18: grid cell (x=2, y=1) is 'B', which is not a tile"),
        (g(&["XXPXX", "O 02O", "X1  X", "XDXSX"]), "t.layout:3:18: grid cell (x=2, y=1) is '0', which is not a tile"),
        (g(&["XXPXX", "O  2O", "X1  X", "XDXSX", "XXXX "]), "t.layout:6:16: grid row 5 has 4 cells"),
        (g(&["XXPXX", "O   O", "X1  2", "XDXSX"]), "t.layout:4:20: grid cell (x=4, y=2) on the right border is '2'"),
        (g(&["XXPXX", "O  2O", "X1  X", "XDX X"]), "t.layout:5:19: grid cell (x=3, y=3) on the bottom border is ' '"),
        (g(&["XXPXX", "O   O", "X   X", "XDXSX"]), "t.layout:2:13: grid has no players"),
        (g(&["XXPXX", "O  2O", "X1  X", "XXXSX"]), "t.layout:2:13: grid has no 'D' (dish dispenser)"),
        (g(&["XXPXX", "O  2O", "X1  X", "XDXXX"]), "t.layout:2:13: grid has no 'S' (serving counter)"),
        (g(&["XXXXX", "O  2O", "X1  X", "XDXSX"]), "t.layout:2:13: grid has no 'P' (pot)"),
        (g(&["XXPXX", "X  2X", "X1  X", "XDXSX"]), "t.layout:2:13: grid has no ingredient dispenser"),
        (g(&["", "XXX"]), "t.layout:2:16: grid row 1 is empty"),
        (g(&[&"X".repeat(256), &format!("O1{}2S", " ".repeat(252)), &format!("P{}D", "X".repeat(254))]), "t.layout:2:13: grid is 256x3; at most 255x255 is supported"),
        (g(&["XXPXX", "", "X1  X"]), "t.layout:3:1: grid row 2 has 0 cells"),
        (layout_with("XXX", ORDERS).replace("\"\"\"XXX\"\"\"", "42"), "t.layout:2:13: grid must be a string, found an int"),
        (format!("{{{ORDERS}}}"), "t.layout:1:1: missing key 'grid'"),
    ];
    check(&cases);
}

fn check(cases: &[(String, &str)]) {
    let mut failures = Vec::new();
    for (text, want) in cases {
        let got = parse_err(text).to_string();
        if !got.starts_with(&format!("layouts/{want}")) {
            failures.push(format!("\n{text}\n got: {got}\nwant: layouts/{want}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:{}",
        failures.len(),
        cases.len(),
        failures.concat()
    );
}

#[test]
fn other_errors_name_the_value() {
    let cases: Vec<(String, &str)> = vec![
        ("[1, 2]".to_string(), "t.layout:1:1: expected a dict at the top of the file, found a list"),
        ("{'grid': 'X' 'Y',, }".to_string(), "t.layout:1:18: expected a value, found ','"),
        ("{1: 2}".to_string(), "t.layout:1:2: expected a string key, found an int"),
        ("{\n  'grid': '''XX\n  X".to_string(), "t.layout:2:11: unterminated string"),
        // Orders.
        (layout_with(GRID, "\"start_all_orders\": {},"), "t.layout:6:21: start_all_orders must be a list"),
        (layout_with(GRID, "\"start_all_orders\": [\"onion\"],"), "t.layout:6:22: an order in start_all_orders must be a dict"),
        (layout_with(GRID, "\"start_all_orders\": [{\"ingredient\": [\"onion\"]}],"), "t.layout:6:23: unexpected key \"ingredient\""),
        (layout_with(GRID, "\"start_all_orders\": [{}],"), "t.layout:6:22: an order in start_all_orders is missing \"ingredients\""),
        (layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": [\"carrot\"]}],"), "t.layout:6:39: unknown ingredient \"carrot\""),
        (layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": []}],"), "t.layout:6:38: an order in start_all_orders has no ingredients"),
        (layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": \"onion\"}],"), "t.layout:6:38: ingredients must be a list"),
        (
            layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": [\"onion\"]*4}],"),
            "t.layout:6:47: expected ',' or '}', found '*'",
        ),
        (
            layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": [\"onion\", \"onion\", \"onion\", \"onion\"]}],"),
            "t.layout:6:38: an order in start_all_orders has 4 ingredients; max_num_ingredients is 3",
        ),
        (
            layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": [\"onion\"]}, {\"ingredients\": [\"onion\"]}],"),
            "t.layout:6:50: order ['onion'] appears twice in start_all_orders (first at 6:22)",
        ),
        (extra("\"start_bonus_orders\": [{\"ingredients\": [\"tomato\"]}],"), "t.layout:7:24: bonus order ['tomato'] is not in start_all_orders"),
        (
            extra("\"start_bonus_orders\": [{\"ingredients\": [\"onion\"]*3}],"),
            "t.layout:7:49: expected ',' or '}', found '*'",
        ),
        (
            extra("\"start_bonus_orders\": [{\"ingredients\": [\"onion\", \"onion\", \"onion\"]}, {\"ingredients\": [\"onion\", \"onion\", \"onion\"]}],"),
            "t.layout:7:70: order ['onion', 'onion', 'onion'] appears twice in start_bonus_orders",
        ),
        // Old dynamics.
        (
            layout_with(GRID, "\"start_all_orders\": [{\"ingredients\": [\"onion\", \"onion\", \"onion\"]}, {\"ingredients\": [\"tomato\"]}], \"old_dynamics\": True,"),
            "t.layout:6:68: old_dynamics needs every order to have exactly 3 ingredients, but order ['tomato'] has 1",
        ),
        (extra("\"old_dynamics\": 1,"), "t.layout:7:17: old_dynamics must be True or False, found 1"),
        // Numbers and dicts.
        (extra("\"order_bonus\": \"2\","), "t.layout:7:16: order_bonus must be a number, found \"2\""),
        (extra("\"order_bonus\": float('nan'),"), "t.layout:7:16: order_bonus must be a number, found NaN"),
        (extra("\"rew_shaping_params\": [],"), "t.layout:7:23: rew_shaping_params must be None or a dict, found a list"),
        (extra("\"rew_shaping_params\": {\"PLACEMENT_IN_POT_REW\": 3},"), "t.layout:7:23: rew_shaping_params is missing \"DISH_PICKUP_REWARD\""),
        (extra("\"rew_shaping_params\": {\"PLACEMENT_IN_POT_REW\": 3, \"DISH_PICKUP_REWARD\": \"3\", \"SOUP_PICKUP_REWARD\": 5, \"DISH_DISP_DISTANCE_REW\": 0, \"POT_DISTANCE_REW\": 0, \"SOUP_DISTANCE_REW\": 0},"), "t.layout:7:73: DISH_PICKUP_REWARD must be a number, found \"3\""),
        (extra("\"start_state\": {1: 2},"), "t.layout:7:17: start_state: expected a string key, found an int"),
        (extra("\"start_state\": [],"), "t.layout:7:16: start_state must be a dict"),
        (extra("\"start_state\": {\"timestep\": float('inf')},"), "t.layout:7:29: start_state: inf cannot be stored in JSON"),
        // Recipe configuration, in the reference's order of checks.
        (extra("\"tomato_time\": 2,"), "t.layout:7:1: must specify both 'onion_time' and 'tomato_time'"),
        (extra("\"onion_value\": 2,"), "t.layout:7:1: must specify both 'onion_value' and 'tomato_value'"),
        (extra("\"onion_value\": 2, \"tomato_value\": 3, \"delivery_reward\": 5,"), "t.layout:7:38: 'delivery_reward' is incompatible with '<ingredient>_value'"),
        (extra("\"onion_value\": 2, \"tomato_value\": 3, \"recipe_values\": [5],"), "t.layout:7:38: 'recipe_values' is incompatible with '<ingredient>_value'"),
        (extra("\"delivery_reward\": 5, \"recipe_values\": [5],"), "t.layout:7:1: 'delivery_reward' is incompatible with 'recipe_values'"),
        (extra("\"onion_time\": 2, \"tomato_time\": 3, \"cook_time\": 5,"), "t.layout:7:36: 'cook_time' is incompatible with '<ingredient>_time'"),
        (extra("\"onion_time\": 2, \"tomato_time\": 3, \"recipe_times\": [5],"), "t.layout:7:36: 'recipe_times' is incompatible with '<ingredient>_time'"),
        (extra("\"cook_time\": 5, \"recipe_times\": [5],"), "t.layout:7:1: 'cook_time' is incompatible with 'recipe_times'"),
        (layout_with(GRID, "\"recipe_values\": [5],"), "t.layout:6:18: recipe_values needs a non-empty start_all_orders"),
        (extra("\"recipe_times\": [5, 6],"), "t.layout:7:17: recipe_times has 2 entries but start_all_orders has 1"),
        (extra("\"recipe_values\": 5,"), "t.layout:7:18: recipe_values must be a list, found an int"),
        (extra("\"recipe_values\": [None],"), "t.layout:7:19: a recipe value must be a number, found None"),
        (extra("\"recipe_times\": [2.5],"), "t.layout:7:18: a recipe time must be a non-negative integer number of ticks, found 2.5"),
        (extra("\"recipe_times\": [None],"), "t.layout:7:18: a recipe time must be a non-negative integer, found None"),
        (extra("\"cook_time\": -1,"), "t.layout:7:14: cook_time must be a non-negative integer number of ticks, found -1"),
        (extra("\"onion_time\": 1, \"tomato_time\": \"5\","), "t.layout:7:33: tomato_time must be a non-negative integer number of ticks, found \"5\""),
        (extra("\"onion_value\": float('inf'), \"tomato_value\": 1,"), "t.layout:7:16: onion_value must be finite (the reference would compute inf * 0 = nan for recipes without onions), found inf"),
        (extra("\"delivery_reward\": \"x\","), "t.layout:7:20: delivery_reward must be a number, found \"x\""),
        (extra("\"max_num_ingredients\": 0,"), "t.layout:7:24: max_num_ingredients must be an integer from 1 to 5, found 0"),
        (extra("\"max_num_ingredients\": 6,"), "t.layout:7:24: max_num_ingredients must be an integer from 1 to 5, found 6"),
        (extra("\"onion_time\": 4000000000, \"tomato_time\": 1,"), "t.layout:7:1: cook time of ['onion', 'onion'] overflows"),
    ];
    check(&cases);
}

#[test]
fn recipe_settings_follow_the_reference_truthiness() {
    let book = |settings: &str| Layout::parse("t", "t", &extra(settings)).unwrap().recipes;
    // Zero (and None) settings count as unset and fall through to the next rule or to 20.
    let b = book("\"delivery_reward\": 0, \"cook_time\": None,");
    assert_eq!((b.value(OOO), b.time(OOO)), (20.0, 20));
    let b = book("\"onion_value\": 0, \"tomato_value\": 5, \"onion_time\": 3, \"tomato_time\": 0,");
    assert_eq!((b.value(OOO), b.time(OOO)), (20.0, 20));
    let b = book("\"delivery_reward\": 7.5, \"cook_time\": 4,");
    assert_eq!((b.value(T), b.time(OT), b.value(OOO)), (7.5, 4, 7.5));
    // A listed zero in recipe_values is a value, not "unset".
    let b = book("\"recipe_values\": [0], \"recipe_times\": [0],");
    assert_eq!(
        (b.value(OOO), b.time(OOO), b.value(O), b.time(O)),
        (0.0, 0, 20.0, 20)
    );
    let b = book("\"delivery_reward\": float('inf'),");
    assert_eq!((b.value(O), b.value(T)), (f64::INFINITY, f64::INFINITY));
    let b = book("\"max_num_ingredients\": 4, \"onion_time\": 2, \"tomato_time\": 3,");
    assert_eq!(b.all_recipes().len(), 14);
    assert_eq!(b.time(Recipe::new(2, 2)), 10);
    // Orders up to the new maximum parse.
    let l = Layout::parse(
        "t",
        "t",
        &layout_with(
            GRID,
            "'max_num_ingredients': 4, 'start_all_orders': [{'ingredients': ('onion',) * 1}]",
        ),
    );
    assert!(l.is_err(), "only literals, no operators");
    let l = Layout::parse("t", "t", &layout_with(GRID, "'max_num_ingredients': 4, 'start_all_orders': [{'ingredients': ('tomato', 'onion', 'onion', 'onion')}]")).unwrap();
    assert_eq!(l.all_orders, vec![Recipe::new(3, 1)]);
    // Orders sort by the reference's int(recipe), whose base is max_num_ingredients + 1: with 4, oooo (4)
    // comes before t (5), and with the default 3 the order is Recipe's own.
    let four = "'max_num_ingredients': 4, 'start_all_orders': [{'ingredients': ['tomato']}, {'ingredients': ['onion'] }, {'ingredients': ['onion', 'onion', 'onion', 'onion']}, {'ingredients': ['onion', 'tomato']}]";
    let l = Layout::parse("t", "t", &layout_with(GRID, four)).unwrap();
    assert_eq!(l.all_orders, vec![O, Recipe::new(4, 0), T, OT]);
    let three = "'start_all_orders': [{'ingredients': ['onion', 'tomato']}, {'ingredients': ['tomato', 'tomato', 'tomato']}, {'ingredients': ['onion'] }, {'ingredients': ['tomato']}]";
    let l = Layout::parse("t", "t", &layout_with(GRID, three)).unwrap();
    assert_eq!(l.all_orders, vec![O, T, TTT, OT]);
    let mut sorted = l.all_orders.clone();
    sorted.sort();
    assert_eq!(l.all_orders, sorted);
}

#[test]
fn other_settings_and_warnings() {
    let l = Layout::parse(
        "t",
        "t",
        &extra("'order_bonus': 3, 'rew_shaping_params': {'PLACEMENT_IN_POT_REW': 1, 'DISH_PICKUP_REWARD': 2, 'SOUP_PICKUP_REWARD': 4, 'DISH_DISP_DISTANCE_REW': 0, 'POT_DISTANCE_REW': 0, 'SOUP_DISTANCE_REW': 0.5, 'EXTRA': 1}, 'cook_tme': 5, 'order_bonus': 4, 'old_dynamics': True, 'start_state': None"),
    )
    .unwrap();
    assert_eq!(l.order_bonus, 4.0, "the last repeated key wins");
    assert_eq!(
        (
            l.shaping.placement_in_pot,
            l.shaping.dish_pickup,
            l.shaping.soup_pickup,
            l.shaping.soup_distance
        ),
        (1.0, 2.0, 4.0, 0.5)
    );
    assert!(l.old_dynamics);
    assert_eq!(
        l.recipes.time(OOO),
        20,
        "the misspelled cook_tme does nothing, as in the reference"
    );
    assert_eq!(l.warnings.len(), 3, "{:?}", l.warnings);
    assert!(
        l.warnings[0].contains("unknown key 'cook_tme' at 7:210"),
        "{:?}",
        l.warnings
    );
    assert!(
        l.warnings[1].contains("key 'order_bonus' appears at 7:1 and 7:225"),
        "{:?}",
        l.warnings
    );
    assert!(
        l.warnings[2].contains("\"EXTRA\" in rew_shaping_params at 7:197"),
        "{:?}",
        l.warnings
    );
    assert_eq!(l.origin, "t");
    assert_eq!(l.name, "t");

    // Python spellings the reference files use: single quotes, tuples, comments, trailing commas.
    let l = Layout::parse("t", "t", "# a comment\n{'grid': 'XXPXX\\nO  2O\\nX1  X\\nXDXSX', 'start_all_orders': ({'ingredients': ('onion',)},), 'order_bonus': -float(\"inf\"),}").unwrap();
    assert_eq!(l.all_orders, vec![O]);
    assert_eq!(l.order_bonus, f64::NEG_INFINITY);
    // Grid errors inside an escaped string still point at the source character.
    let e = parse_err("{'grid': 'XXPXX\\nO  2O\\nX1 BX\\nXDXSX'}");
    assert_eq!(e.to_string(), "layouts/t.layout:1:28: grid cell (x=3, y=2) is 'B', which is not a tile (X O T P D S, space, digits 1-9)");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn layout_parse_never_panics_on_mutations(edits in proptest::collection::vec((0usize..400, 0u8..3, "\\PC"), 1..6)) {
        let mut text: Vec<char> = extra("'start_bonus_orders': [], 'order_bonus': 2, 'onion_value': 1, 'tomato_value': 2").chars().collect();
        for (at, kind, s) in edits {
            let at = at % (text.len() + 1);
            let c = s.chars().next().unwrap_or(' ');
            match kind {
                0 => text.insert(at, c),
                1 if at < text.len() => { text.remove(at); }
                _ if at < text.len() => text[at] = c,
                _ => {}
            }
        }
        let text: String = text.into_iter().collect();
        let _ = Layout::parse("t", "t", &text).map(|l| l.grid_string());
    }
}

/// Random grids (a seeded generator biased towards nearly valid kitchens): every accepted grid obeys every
/// rule and round-trips through `grid_string`, every rejected one gets a located error, and both happen often.
#[test]
fn random_grids_are_accepted_exactly_when_valid() {
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    let (mut accepted, mut rejected) = (0, 0);
    for _ in 0..3000 {
        let (w, h) = (3 + next(5), 3 + next(4));
        let rows: Vec<String> = (0..h)
            .map(|y| {
                (0..w)
                    .map(|x| {
                        let border = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
                        let pool: &[u8] = if border { b"XXXXOTPDS" } else { b"      X12B" };
                        let pool = if next(40) == 0 {
                            b"XOTPDS 12B0".as_slice()
                        } else {
                            pool
                        };
                        pool[next(pool.len())] as char
                    })
                    .collect()
            })
            .collect();
        let text = format!(
            "{{'grid': '''{}''', 'start_all_orders': []}}",
            rows.join("\n")
        );
        let cells: Vec<char> = rows.iter().flat_map(|r| r.chars()).collect();
        let count = |c: char| cells.iter().filter(|&&x| x == c).count();
        let border_ok = rows.iter().enumerate().all(|(y, r)| {
            r.chars().enumerate().all(|(x, c)| {
                !(x == 0 || y == 0 || x + 1 == w || y + 1 == h) || "XOTPDS".contains(c)
            })
        });
        let valid = border_ok
            && count('1') == 1
            && count('2') <= 1
            && count('B') == 0
            && count('0') == 0
            && count('D') > 0
            && count('S') > 0
            && count('P') > 0
            && count('O') + count('T') > 0;
        match Layout::parse("t", "t", &text) {
            Ok(l) => {
                assert!(valid, "accepted an invalid grid:\n{}", rows.join("\n"));
                accepted += 1;
                assert_eq!((l.width, l.height), (w, h));
                assert_eq!(l.start_positions.len(), count('1') + count('2'));
                assert_eq!(l.grid_string(), rows.join("\n"));
            }
            Err(e) => {
                assert!(!valid, "rejected a valid grid:\n{}\n{e}", rows.join("\n"));
                assert!(e.loc.is_some() && e.to_string().starts_with("t:"), "{e}");
                rejected += 1;
            }
        }
    }
    assert!(
        accepted > 100 && rejected > 1000,
        "accepted {accepted}, rejected {rejected}"
    );
}
