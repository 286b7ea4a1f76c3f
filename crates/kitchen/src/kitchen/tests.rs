//! The step's per-cell table ([`Cell`]) and its skipping of no-op interacts, checked against the rules
//! they were compiled from on every layout of the repository (and the reference's when present).

use super::*;
use crate::recipe::Ingredient;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Every kitchen to check: each layout file under the repository's `layouts/` (and the reference's,
/// when `../shared` is there), with both dynamics where the layout allows them.
fn kitchens() -> Vec<(String, Kitchen)> {
    let mut out = Vec::new();
    for (name, text) in testdata::layout_files() {
        let layout = Layout::parse(&name, &name, &text).unwrap_or_else(|e| panic!("{e}"));
        for old in [false, true] {
            if let Ok(k) = layout
                .clone()
                .with_old_dynamics(old)
                .map_err(|e| e.to_string())
                .and_then(|l| Kitchen::new(l).map_err(|e| e.to_string()))
            {
                out.push((format!("{name} (old dynamics {old})"), k));
            }
        }
    }
    assert!(out.len() >= 10, "only {} kitchens found", out.len());
    out
}

/// One item of each kind `held_kind` tells apart (a ready and an idle soup both count as soup).
fn held_variants() -> [Option<Item>; 6] {
    let onions = [Ingredient::Onion; 3];
    [
        None,
        Some(Item::Onion),
        Some(Item::Tomato),
        Some(Item::Dish),
        Some(Item::Soup(Soup::new(&onions, 20))),
        Some(Item::Soup(Soup::new(&onions[..1], -1))),
    ]
}

/// The table gives, for every cell and action, the move the rule gives (the neighbour if it is
/// floor, else stay), and for every facing the no-op mask of the tile faced.
#[test]
fn every_cell_entry_equals_the_rules() {
    for (name, k) in kitchens() {
        assert_eq!(k.cells.len(), k.width() * k.height(), "{name}");
        for y in 0..k.height() {
            for x in 0..k.width() {
                let p = Pos::new(x as u8, y as u8);
                let cell = k.cells[y * k.width() + x];
                for a in Action::ALL {
                    let rule = match a.direction() {
                        Some(d) if k.is_floor(p.step(d)) => p.step(d),
                        _ => p,
                    };
                    assert_eq!(cell.moves[a.index()], rule, "{name} ({x}, {y}) {a:?}");
                }
                for d in Direction::ALL {
                    let want = acts_mask(k.tile(p.step(d)), k.layout().old_dynamics);
                    assert_eq!(cell.acts[d.index()], want, "{name} ({x}, {y}) {d:?}");
                }
            }
        }
    }
}

/// Along random games on every kitchen, both dynamics: (1) whenever the mask says an interact is a
/// no-op, `interact` indeed changes neither the state nor the step's info, whatever the player holds
/// (each held kind is tried on a copy); (2) the step, which skips those interacts and the pot summary
/// with them, leaves the same state and info as running every interacting player's interact (the
/// rule, unfiltered) followed by a step where they stay instead.
#[test]
fn skipped_interacts_are_exactly_the_no_ops() {
    let mut skipped = 0usize;
    let mut acted = 0usize;
    for (seed, (name, k)) in kitchens().into_iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(seed as u64);
        let n = k.num_players();
        let mut s = k.start_state();
        let mut info = StepInfo::default();
        for t in 0..2_000 {
            if t % 400 == 399 {
                k.reset(&mut s);
            }
            // (1) every player, every held kind, on a copy of this state.
            for i in 0..n {
                let p = s.players[i];
                let faced = k.tile(p.pos.step(p.facing));
                for held in held_variants() {
                    let mut c = s.clone();
                    c.players[i].held = held;
                    let may = acts_mask(faced, k.layout().old_dynamics) >> held_kind(&held) & 1;
                    if may == 1 {
                        acted += 1;
                        continue;
                    }
                    skipped += 1;
                    let before = c.clone();
                    let mut got = StepInfo::default();
                    let pots = k.pot_summary(&c);
                    k.interact(&mut c, i, &pots, &mut got);
                    assert_eq!(
                        c, before,
                        "{name} step {t}: player {i} holding {held:?} on {faced:?}"
                    );
                    assert_eq!(
                        got,
                        StepInfo::default(),
                        "{name} step {t}: player {i} holding {held:?}"
                    );
                }
            }
            // (2) the step against the unfiltered rule, mostly interacts so that many are tried.
            let joint: Vec<Action> = (0..n)
                .map(|_| {
                    if rng.gen_bool(0.5) {
                        Action::Interact
                    } else {
                        Action::ALL[rng.gen_range(0..6)]
                    }
                })
                .collect();
            let mut rule = s.clone();
            let mut rule_info = StepInfo::default();
            let pots = k.pot_summary(&rule);
            for (i, a) in joint.iter().enumerate() {
                if *a == Action::Interact {
                    k.interact(&mut rule, i, &pots, &mut rule_info);
                }
            }
            let stays: Vec<Action> = joint
                .iter()
                .map(|a| {
                    if *a == Action::Interact {
                        Action::Stay
                    } else {
                        *a
                    }
                })
                .collect();
            k.step(&mut rule, &stays, &mut StepInfo::default());
            k.step(&mut s, &joint, &mut info);
            assert_eq!(s, rule, "{name} step {t}: {joint:?}");
            assert_eq!(info, rule_info, "{name} step {t}: {joint:?}");
        }
    }
    // Both outcomes were exercised many times.
    assert!(
        skipped > 10_000 && acted > 10_000,
        "skipped {skipped}, acted {acted}"
    );
}
