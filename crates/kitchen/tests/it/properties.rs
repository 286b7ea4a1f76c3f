//! Property tests over random small layouts and random joint actions: whatever the players do, the
//! state stays physically sensible and survives a JSON round trip unchanged.

use kitchen::{Action, Item, Kitchen, Layout, State, StepInfo, Tile};
use proptest::prelude::*;

/// A random valid grid: solid border, random interior, every required tile, `players` start digits.
fn grid_strategy() -> impl Strategy<Value = (String, bool)> {
    (4usize..8, 4usize..7, 1usize..5, any::<bool>())
        .prop_flat_map(|(w, h, players, old)| {
            let interior = (w - 2) * (h - 2);
            let border = 2 * w + 2 * (h - 2);
            (
                Just((w, h, players.min(interior), old)),
                // Interior: mostly floor so players can move and meet.
                proptest::collection::vec(prop_oneof![6 => Just(' '), 1 => Just('X'), 1 => Just('P')], interior),
                proptest::collection::vec(
                    prop_oneof![4 => Just('X'), 1 => Just('O'), 1 => Just('T'), 1 => Just('D'), 1 => Just('P'), 1 => Just('S')],
                    border,
                ),
                proptest::collection::vec(0usize..interior, players),
            )
        })
        .prop_map(|((w, h, players, old), interior, border, starts)| {
            let mut g = vec![vec![' '; w]; h];
            let mut b = border.into_iter();
            for (y, row) in g.iter_mut().enumerate() {
                for (x, cell) in row.iter_mut().enumerate() {
                    if y == 0 || y == h - 1 || x == 0 || x == w - 1 {
                        *cell = b.next().unwrap();
                    }
                }
            }
            for (k, c) in interior.into_iter().enumerate() {
                g[1 + k / (w - 2)][1 + k % (w - 2)] = c;
            }
            // Required tiles on the top border, then the bottom one (corners stay whatever they were).
            for (k, c) in ['D', 'S', 'P', 'O'].into_iter().enumerate() {
                if k < w - 2 {
                    g[0][k + 1] = c;
                } else {
                    g[h - 1][k - (w - 2) + 1] = c;
                }
            }
            // Players on distinct interior cells, made floor.
            let mut used = Vec::new();
            for s in starts.into_iter().take(players) {
                let mut s = s;
                while used.contains(&s) {
                    s = (s + 1) % ((w - 2) * (h - 2));
                }
                used.push(s);
                g[1 + s / (w - 2)][1 + s % (w - 2)] = char::from_digit(used.len() as u32, 10).unwrap();
            }
            let grid: Vec<String> = g.into_iter().map(|r| r.into_iter().collect()).collect();
            (grid.join("\n"), old)
        })
}

fn kitchen_for(grid: &str, old: bool) -> Kitchen {
    // New dynamics: every recipe is ordered (empty list); old dynamics need 3-ingredient orders.
    let orders = if old {
        "[{'ingredients': ['onion', 'onion', 'onion']}, {'ingredients': ['onion', 'tomato', 'tomato']}]"
    } else {
        "[]"
    };
    let text = format!(
        "{{'grid': '''{grid}''', 'start_all_orders': {orders}, 'start_bonus_orders': [], 'onion_value': 3, 'tomato_value': 2, 'onion_time': 2, 'tomato_time': 1}}"
    );
    let layout =
        Layout::parse("proptest", "proptest", &text).unwrap_or_else(|e| panic!("{e}\n{grid}"));
    Kitchen::new(layout.with_old_dynamics(old).unwrap()).unwrap()
}

fn check_invariants(k: &Kitchen, s: &State) -> Result<(), TestCaseError> {
    for (i, p) in s.players.iter().enumerate() {
        prop_assert_eq!(k.tile(p.pos), Tile::Floor, "player {} off the floor", i);
        for q in &s.players[i + 1..] {
            prop_assert_ne!(p.pos, q.pos, "two players on one cell");
        }
    }
    for (n, o) in s.objects.iter().enumerate() {
        let t = k.tile(o.pos);
        prop_assert!(t == Tile::Counter || t == Tile::Pot, "object on {:?}", t);
        if t == Tile::Pot {
            prop_assert!(matches!(o.item, Item::Soup(_)), "a pot holds {:?}", o.item);
        }
        prop_assert!(
            s.objects[n + 1..].iter().all(|q| q.pos != o.pos),
            "two objects on one cell"
        );
    }
    let soups = s
        .objects
        .iter()
        .map(|o| o.item)
        .chain(s.players.iter().filter_map(|p| p.held));
    for item in soups {
        if let Item::Soup(soup) = item {
            prop_assert!(
                soup.len as usize <= k.max_ingredients(),
                "soup over the maximum"
            );
            prop_assert!(
                soup.cooking_tick <= k.cook_time(&soup) as i32,
                "tick past the cook time"
            );
        }
    }
    // Held objects are written at their holder's position.
    let v = k.state_to_json(s);
    for p in v["players"].as_array().unwrap() {
        if !p["held_object"].is_null() {
            prop_assert_eq!(&p["held_object"]["position"], &p["position"]);
        }
    }
    // The direct writer (what the server sends and logs) writes the value's bytes exactly.
    prop_assert_eq!(
        serde_json::to_string(&k.state_view(s)).unwrap(),
        serde_json::to_string(&v).unwrap()
    );
    // JSON round trip is the identity, both ways.
    let back = k
        .state_from_json(&v)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(&back, s);
    prop_assert_eq!(k.state_to_json(&back), v);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_play_keeps_the_state_sensible(
        (grid, old) in grid_strategy(),
        actions in proptest::collection::vec(0usize..6, 0..1200),
    ) {
        let k = kitchen_for(&grid, old);
        let n = k.num_players();
        let mut s = k.start_state();
        let mut info = StepInfo::default();
        check_invariants(&k, &s)?;
        for (t, chunk) in actions.chunks_exact(n).enumerate() {
            let joint: Vec<Action> = chunk.iter().map(|i| Action::ALL[*i]).collect();
            k.step(&mut s, &joint, &mut info);
            prop_assert_eq!(s.timestep as usize, t + 1);
            for i in 0..n {
                prop_assert!(info.sparse[i] >= 0.0 && info.shaped[i] >= 0.0);
            }
            check_invariants(&k, &s)?;
        }
    }
}
