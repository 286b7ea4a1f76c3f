//! `Kitchen::step` (and `Kitchen::reset`) must not allocate: a counting global allocator watches this
//! thread while random joint actions are stepped on every layout in the repository's `layouts/`
//! directory and, when present, every reference layout.

use kitchen::{Action, Kitchen, Layout, StepInfo, MAX_PLAYERS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[global_allocator]
static GLOBAL: testdata::alloc::Counting = testdata::alloc::Counting;

/// Allocations made by `steps` random steps (with a reset every 400) on one kitchen.
fn allocations(k: &Kitchen, steps: usize, seed: u64) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = k.num_players();
    let mut state = k.start_state();
    let mut info = StepInfo::default();
    let mut joint = [Action::Stay; MAX_PLAYERS];
    // Draw the actions up front so only the kitchen runs while armed.
    let plan: Vec<usize> = (0..steps * n).map(|_| rng.gen_range(0..6)).collect();
    let (count, ()) = testdata::alloc::allocations(|| {
        for t in 0..steps {
            if t % 400 == 399 {
                k.reset(&mut state);
            }
            for (i, a) in joint[..n].iter_mut().enumerate() {
                *a = Action::ALL[plan[t * n + i]];
            }
            k.step(&mut state, &joint[..n], &mut info);
        }
    });
    std::hint::black_box(&state);
    count
}

#[test]
fn stepping_never_allocates() {
    let files = testdata::layout_files();
    assert!(!files.is_empty());
    let mut checked = 0;
    for (name, text) in &files {
        let layout = Layout::parse(name, name, text).unwrap_or_else(|e| panic!("{e}"));
        for old in [false, true] {
            let Ok(k) = layout
                .clone()
                .with_old_dynamics(old)
                .map_err(|e| e.to_string())
                .and_then(|l| Kitchen::new(l).map_err(|e| e.to_string()))
            else {
                continue;
            };
            let n = allocations(&k, 2_000, checked as u64);
            assert_eq!(
                n, 0,
                "{name} (old dynamics {old}): {n} allocations while stepping"
            );
            checked += 1;
        }
    }
    eprintln!("no_alloc: {checked} kitchens stepped 2000 times each without allocating");
}
