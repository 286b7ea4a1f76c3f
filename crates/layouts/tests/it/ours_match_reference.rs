//! Our own layout files describe the same kitchens as the reference files of the same name.

use kitchen::Layout;

const CLASSIC_FIVE: [&str; 5] = [
    "asymmetric_advantages",
    "coordination_ring",
    "counter_circuit_o_1order",
    "cramped_room",
    "forced_coordination",
];

#[test]
fn the_classic_five_are_embedded_and_clean() {
    let names = layouts::builtin_names();
    for name in CLASSIC_FIVE {
        assert!(names.contains(&name), "{name} missing from {names:?}");
    }
    for name in names {
        let l = layouts::parse_builtin(name)
            .unwrap()
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(l.warnings.is_empty(), "{name}: {:?}", l.warnings);
        assert_eq!(l.origin, format!("builtin:{name}"));
        assert_eq!(l.name, name);
    }
    assert!(layouts::builtin("no_such_kitchen").is_none());
    assert!(layouts::parse_builtin("no_such_kitchen").is_none());
}

/// Everything but where the layout came from and how its text is formatted.
fn essence(l: &Layout) -> impl PartialEq + std::fmt::Debug {
    (
        (
            l.width,
            l.height,
            l.tiles.clone(),
            l.start_positions.clone(),
        ),
        (l.all_orders.clone(), l.bonus_orders.clone(), l.order_bonus),
        (
            l.shaping.clone(),
            l.recipes.clone(),
            l.old_dynamics,
            l.start_state.clone(),
        ),
    )
}

#[test]
fn ours_parse_to_the_same_layouts_as_the_reference() {
    let Some(dir) = testdata::reference("overcooked_ai/layouts") else {
        return;
    };
    for name in CLASSIC_FIVE {
        let path = dir.join(format!("{name}.layout"));
        let theirs = Layout::parse(
            &path.display().to_string(),
            name,
            &std::fs::read_to_string(&path).unwrap(),
        )
        .unwrap();
        let ours = layouts::parse_builtin(name).unwrap().unwrap();
        assert_eq!(essence(&ours), essence(&theirs), "{name}");
        assert_ne!(
            ours.source, theirs.source,
            "{name}: our file is our own text, not a copy"
        );
    }
}
