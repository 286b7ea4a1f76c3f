//! `coach bench`: throughput benchmarks that print figures (speed targets are checked here, never by
//! timed unit tests).
//!
//! `coach bench kitchen` steps the engine with seeded uniform random joint actions over all six
//! actions. Every 400 steps (one reference episode) the state is reset to the start in place, so
//! objects do not pile up on counters beyond what a real episode sees; the reset does not allocate and
//! is included in the timing, as is drawing the random actions.

use std::time::Instant;

use kitchen::{Action, Kitchen, StepInfo, MAX_PLAYERS};
use rand::distributions::Uniform;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::bench_figures::print_figures;
use super::layout_args::LayoutArgs;

/// Steps per episode between resets (the reference's default horizon).
const EPISODE: u64 = 400;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Which benchmark.
    #[command(subcommand)]
    pub which: Which,
}

/// The benchmarks. Each variant's arguments and code live in their own file (`bench_bots.rs`,
/// `bench_teacher.rs`, `bench_encode.rs`), which use only `bench_figures.rs`, never this one; a new
/// benchmark is one variant here and one match arm in [`run`].
#[derive(clap::Subcommand)]
pub enum Which {
    /// Kitchen stepping speed with random joint actions.
    Kitchen(KitchenArgs),
    /// One teacher round (observe + decide), K = 2, 100 observations per skill.
    Teacher(super::bench_teacher::Args),
    /// Bot-pair playing speed and motion-planner build time.
    Bots(super::bench_bots::Args),
    /// Observation encodings per second (lossless or featurized), beside the Python reference.
    Encode(super::bench_encode::Args),
}

/// Arguments of `coach bench kitchen`.
#[derive(clap::Args)]
pub struct KitchenArgs {
    /// The layout.
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Use the old dynamics.
    #[arg(long)]
    pub old_dynamics: bool,
    /// Total steps over all threads.
    #[arg(long, default_value_t = 10_000_000)]
    pub steps: u64,
    /// RNG seed (thread t uses seed + t).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Threads, each with its own state and RNG.
    #[arg(long, default_value_t = 1)]
    pub threads: u64,
    /// Print one JSON line instead of a sentence.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.which {
        Which::Kitchen(a) => run_kitchen(a),
        Which::Teacher(a) => super::bench_teacher::run(a),
        Which::Bots(a) => super::bench_bots::run(a),
        Which::Encode(a) => super::bench_encode::run(a),
    }
}

/// Steps one state `steps` times; returns the total sparse reward so the work cannot be optimized away.
fn bench_thread(k: &Kitchen, steps: u64, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = k.num_players();
    let mut state = k.start_state();
    let mut info = StepInfo::default();
    let mut joint = [Action::Stay; MAX_PLAYERS];
    let mut total = 0.0;
    // Built once: `gen_range` on a u32 range uses a fast conservative bound that, for 36 joint
    // actions, rejected 44% of draws (a loop branch mispredicted on most steps, 1.8 draws a step);
    // `Uniform::new` computes the exact bound (4 draws in 2^32 rejected), the same distribution.
    let joint_codes = Uniform::new(0, 6u32.pow(n as u32));
    for t in 0..steps {
        if t % EPISODE == 0 && t > 0 {
            k.reset(&mut state);
        }
        // One uniform draw over all 6^n joint actions, split into base-6 digits (exactly uniform,
        // one RNG call per step instead of one per player).
        let mut code = rng.sample(joint_codes);
        for a in joint[..n].iter_mut() {
            *a = Action::ALL[(code % 6) as usize];
            code /= 6;
        }
        k.step(&mut state, &joint[..n], &mut info);
        total += info.sparse[0] + info.shaped[0];
    }
    std::hint::black_box(&state);
    total
}

fn run_kitchen(a: KitchenArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.threads >= 1, "--threads must be at least 1");
    let k = a.layout.load(a.old_dynamics)?;
    let per = a.steps / a.threads;
    let steps = per * a.threads;
    let start = Instant::now();
    let total: f64 = if a.threads == 1 {
        bench_thread(&k, steps, a.seed)
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..a.threads)
                .map(|t| {
                    let k = &k;
                    s.spawn(move || bench_thread(k, per, a.seed.wrapping_add(t)))
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap_or(0.0)).sum()
        })
    };
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(total);
    let rate = steps as f64 / seconds;
    print_figures(
        a.json,
        serde_json::json!({
            "layout": k.layout().name, "steps": steps, "threads": a.threads,
            "seconds": seconds, "steps_per_sec": rate,
        }),
        || {
            format!(
                "{}: {steps} steps on {} thread(s) in {seconds:.3} s = {:.2} M steps/s",
                k.layout().name,
                a.threads,
                rate / 1e6
            )
        },
    );
    Ok(())
}
