//! Encoding must not allocate: a counting global allocator watches this thread while both encoders
//! encode (per player, per state and in batches, as f32 and u8) states of random play on every layout
//! in the repository's `layouts/` directory.

use encodings::{Featurizer, Lossless};
use kitchen::{Action, Kitchen, State, StepInfo};

#[global_allocator]
static GLOBAL: testdata::alloc::Counting = testdata::alloc::Counting;

/// States of an episode of pseudo-random joint actions (a fixed linear congruential sequence).
fn episode(k: &Kitchen, steps: usize) -> Vec<State> {
    let mut s = k.start_state();
    let mut info = StepInfo::default();
    let mut x: u64 = 12345;
    let mut out = vec![s.clone()];
    for _ in 0..steps {
        let mut joint = [Action::Stay; 2];
        for a in &mut joint {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *a = Action::ALL[(x >> 33) as usize % 6];
        }
        k.step(&mut s, &joint, &mut info);
        out.push(s.clone());
    }
    out
}

#[test]
fn the_counter_sees_an_allocation() {
    let (n, v) = testdata::alloc::allocations(|| std::hint::black_box(vec![1u8; 8]));
    drop(v);
    assert!(n >= 1);
}

#[test]
fn encoding_allocates_nothing_on_any_layout() {
    let mut checked = 0;
    for name in layouts::builtin_names() {
        let layout = layouts::parse_builtin(name).unwrap().unwrap();
        let k = Kitchen::new(layout).unwrap();
        if k.num_players() != 2 {
            continue;
        }
        let states = episode(&k, 400);
        let lossless = Lossless::new(&k, 400).unwrap();
        let featurizer = Featurizer::new(&k, 2).unwrap();
        let mut lf = vec![0f32; 2 * lossless.len()];
        let mut lu = vec![0u8; 2 * lossless.len()];
        let mut ff = vec![0f32; 2 * featurizer.len()];
        let mut batch = vec![0f32; states.len() * 2 * featurizer.len()];
        let mut lbatch = vec![0u8; states.len() * 2 * lossless.len()];
        let (n, ()) = testdata::alloc::allocations(|| {
            for s in &states {
                lossless.encode(s, &mut lf).unwrap();
                lossless.encode(s, &mut lu).unwrap();
                featurizer.encode(s, &mut ff).unwrap();
                featurizer
                    .encode_player(s, 1, &mut ff[..featurizer.len()])
                    .unwrap();
            }
            featurizer.encode_batch(&states, &mut batch).unwrap();
            lossless.encode_batch(&states, &mut lbatch).unwrap();
        });
        assert_eq!(n, 0, "{name}: {n} allocations while encoding");
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} two-player layouts checked");
}
