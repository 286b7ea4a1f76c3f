//! The encoders' contract without the reference: shapes, buffer layouts, element types, and errors
//! (never panics) for what the reference does not support.

use encodings::{EncodeError, Encoding, Featurizer, Kind, Lossless};
use kitchen::{Direction, Item, Kitchen, Layout, Pos};

fn kitchen(name: &str) -> Kitchen {
    Kitchen::new(layouts::parse_builtin(name).unwrap().unwrap()).unwrap()
}

#[test]
fn shapes_follow_the_references_formulas() {
    let k = kitchen("cramped_room");
    let l = Lossless::new(&k, 400).unwrap();
    assert_eq!(l.shape(), [5, 4, 26]);
    assert_eq!(l.len(), 5 * 4 * 26);
    for (pots, len) in [(0, 56), (1, 76), (2, 96), (3, 116)] {
        let f = Featurizer::new(&k, pots).unwrap();
        // num_players * (num_pots * 10 + 28)
        assert_eq!(f.len(), len);
        assert_eq!(f.len(), 2 * (pots * 10 + 28));
        assert_eq!(f.shape(), [len]);
    }
    assert_eq!(l.kind(), Kind::Lossless);
    assert_eq!(l.player_shape(), vec![5, 4, 26]);
    assert_eq!(l.batch_shape(3), vec![3, 2, 5, 4, 26]);
}

#[test]
fn the_start_state_of_cramped_room_encodes_as_the_reference_lays_it_out() {
    let k = kitchen("cramped_room");
    let s = k.start_state();
    let l = Lossless::new(&k, 400).unwrap();
    let mut out = vec![0f32; 2 * l.len()];
    l.encode(&s, &mut out).unwrap();
    let at = |p: usize, x: usize, y: usize, c: usize| out[p * l.len() + (x * 4 + y) * 26 + c];
    // Player 1 (index 0) starts at (1, 2) facing north; player 2 at (3, 1).
    assert_eq!(at(0, 1, 2, 0), 1.0);
    assert_eq!(at(0, 1, 2, 2), 1.0);
    assert_eq!(at(0, 3, 1, 1), 1.0);
    assert_eq!(at(0, 3, 1, 6), 1.0);
    // Player-centric: for player 1, player 2's channels come first.
    assert_eq!(at(1, 3, 1, 0), 1.0);
    assert_eq!(at(1, 1, 2, 1), 1.0);
    // Terrain: the pot at (2, 0), a counter at (0, 0), onions at (0, 1), dishes at (1, 3), serving at (3, 3).
    assert_eq!(at(0, 2, 0, 10), 1.0);
    assert_eq!(at(0, 0, 0, 11), 1.0);
    assert_eq!(at(0, 0, 1, 12), 1.0);
    assert_eq!(at(0, 1, 3, 14), 1.0);
    assert_eq!(at(0, 3, 3, 15), 1.0);
    assert_eq!(out.iter().filter(|v| **v != 0.0).count(), 2 * (4 + 14));
    // No urgency at timestep 0 of 400; on once fewer than 40 steps are left.
    assert_eq!(at(0, 0, 0, 25), 0.0);
    let late = Lossless::new(&k, 39).unwrap();
    late.encode(&s, &mut out).unwrap();
    assert!((0..2 * 5 * 4).all(|c| out[c * 26 + 25] == 1.0));

    let f = Featurizer::new(&k, 2).unwrap();
    let mut v = vec![0f32; 2 * f.len()];
    f.encode(&s, &mut v).unwrap();
    let p0 = &v[..96];
    assert_eq!(&p0[0..4], &[1.0, 0.0, 0.0, 0.0]); // facing north
    assert_eq!(&p0[4..8], &[0.0; 4]); // empty-handed
    assert_eq!(&p0[8..10], &[-1.0, -1.0]); // the onion dispenser at (0, 1)
    assert_eq!(&p0[20..22], &[0.0, 0.0]); // no counter is a goal: empty counters are never found
    assert_eq!(&p0[92..94], &[2.0, -1.0]); // the other player relative to this one
    assert_eq!(&p0[94..96], &[1.0, 2.0]); // this player's position
}

#[test]
fn u8_batch_and_per_player_forms_agree_with_f32() {
    let k = kitchen("asymmetric_advantages");
    let mut s = k.start_state();
    s.players[0].held = Some(Item::Onion);
    s.players[1].facing = Direction::East;
    let l = Lossless::new(&k, 400).unwrap();
    let mut f32s = vec![0f32; 2 * l.len()];
    let mut u8s = vec![0u8; 2 * l.len()];
    l.encode(&s, &mut f32s).unwrap();
    l.encode(&s, &mut u8s).unwrap();
    assert!(f32s.iter().zip(&u8s).all(|(a, b)| *a == *b as f32));
    let states = vec![k.start_state(), s.clone()];
    let mut batch = vec![0f32; 2 * 2 * l.len()];
    l.encode_batch(&states, &mut batch).unwrap();
    assert_eq!(&batch[2 * l.len()..], &f32s[..]);
    let mut one = vec![0f32; l.len()];
    l.encode_player(&s, 1, &mut one).unwrap();
    assert_eq!(&one[..], &f32s[l.len()..]);
}

#[test]
fn what_the_reference_does_not_support_is_an_error_not_a_panic() {
    let text = "{\"grid\": \"\"\"XXPXX\nO1 2O\nX 3 X\nXDXSX\"\"\"}";
    let three = Kitchen::new(Layout::parse("test:three", "three", text).unwrap()).unwrap();
    assert_eq!(three.num_players(), 3);
    let e = Featurizer::new(&three, 2).unwrap_err();
    assert_eq!(
        e,
        EncodeError::Players {
            layout: "three".into(),
            players: 3
        }
    );
    assert!(e.to_string().contains("exactly 2"), "{e}");
    assert!(Lossless::new(&three, 400).is_err());

    let k = kitchen("cramped_room");
    let f = Featurizer::new(&k, 2).unwrap();
    let l = Lossless::new(&k, 400).unwrap();
    let mut s = k.start_state();
    let mut short = vec![0f32; 95];
    assert_eq!(
        f.encode_player(&s, 0, &mut short),
        Err(EncodeError::Buffer {
            expected: 96,
            got: 95
        })
    );
    let mut out = vec![0f32; 96];
    assert_eq!(
        f.encode_player(&s, 2, &mut out),
        Err(EncodeError::PlayerIndex(2))
    );
    s.players[1].pos = Pos::new(0, 0); // a counter
    let e = f.encode_player(&s, 0, &mut out).unwrap_err();
    assert!(e.to_string().starts_with("players[1].position"), "{e}");
    let mut grid = vec![0f32; 2 * l.len()];
    assert!(l.encode(&s, &mut grid).is_err());
    s.players.pop();
    assert_eq!(
        l.encode(&s, &mut grid),
        Err(EncodeError::StatePlayers { got: 1 })
    );
}

#[test]
fn scrambled_states_give_values_or_errors_never_panics() {
    use kitchen::{Object, Soup};
    let mut x: u64 = 99;
    let mut next = |n: u64| {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 33) % n
    };
    for name in layouts::builtin_names() {
        let k = Kitchen::new(layouts::parse_builtin(name).unwrap().unwrap()).unwrap();
        if k.num_players() != 2 {
            continue;
        }
        let (w, h) = (k.width() as u64 + 2, k.height() as u64 + 2);
        let l = Lossless::new(&k, 400).unwrap();
        let f = Featurizer::new(&k, 2).unwrap();
        let (mut a, mut b) = (vec![0u8; 2 * l.len()], vec![0f32; 2 * f.len()]);
        let mut ok = 0;
        for _ in 0..2000 {
            let mut s = k.start_state();
            let item = |r: u64| match r {
                0 => None,
                1 => Some(Item::Onion),
                2 => Some(Item::Tomato),
                3 => Some(Item::Dish),
                _ => Some(Item::Soup(Soup::new(
                    &[kitchen::Ingredient::Onion; 3][..(r as usize % 4)],
                    r as i32 % 30 - 1,
                ))),
            };
            for p in &mut s.players {
                p.pos = Pos::new(next(w) as u8, next(h) as u8);
                p.facing = Direction::ALL[next(4) as usize];
                p.held = item(next(9));
            }
            for _ in 0..next(4) {
                if let Some(it) = item(1 + next(8)) {
                    let pos = Pos::new(next(w) as u8, next(h) as u8);
                    s.objects.push(Object { pos, item: it });
                }
            }
            s.timestep = next(500) as u32;
            let r1 = l.encode(&s, &mut a);
            let r2 = f.encode(&s, &mut b);
            assert_eq!(r1.is_ok(), r2.is_ok(), "{name}: {s:?}");
            ok += usize::from(r1.is_ok());
        }
        assert!(ok > 0, "{name}: no scrambled state was encodable");
    }
}
