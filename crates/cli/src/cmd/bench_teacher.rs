//! `coach bench teacher`: the cost of one teacher round with K = 2 and 100 observations per skill:
//! absorbing the round's observation plus `decide` (for the MAP estimator the refit happens there,
//! warm-started; for the filter the update is in `observe`). The prepared teacher is cloned outside
//! the timed region each iteration, so every measured round sees exactly 100 observations per skill.
//! The data come from a slow simulated learner (P from about 0.2 to 0.9 over the history).

use anyhow::Context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;
use teacher::sim::Student;
use teacher::{EstimatorKind, Strategy, Teacher, TeacherConfig};

use super::bench_figures::print_figures;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Strategy to time.
    #[arg(long, default_value = "thompson")]
    pub strategy: String,
    /// Estimator: filter or map.
    #[arg(long, default_value = "filter")]
    pub estimator: String,
    /// Observations per skill before timing.
    #[arg(long, default_value_t = 100)]
    pub history: usize,
    /// Timed rounds.
    #[arg(long, default_value_t = 20_000)]
    pub iters: usize,
    /// Seed of the simulated student and the teacher's draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON line {"median_us":..,"p99_us":..,...}.
    #[arg(long)]
    pub json: bool,
}

/// Runs the benchmark.
pub fn run(args: Args) -> anyhow::Result<()> {
    let strategy: Strategy = args.strategy.parse().context("--strategy")?;
    let estimator: EstimatorKind = args.estimator.parse().context("--estimator")?;
    let mut cfg = TeacherConfig::new(2, strategy);
    cfg.estimator = estimator;
    let mut base = Teacher::new(cfg)?;
    let mut world = ChaCha8Rng::seed_from_u64(args.seed);
    // A slow learner keeps P in the informative range over 100 practices (a fast one saturates at
    // v = 1, where the likelihood is flat and the fit is not representative).
    let mut student = Student {
        theta: vec![-1.5, -1.5],
        eta: vec![0.04, 0.02],
        epsilon: 0.2,
    };
    for r in 0..2 * args.history {
        let k = r % 2;
        base.observe(k, student.practise(k, &mut world))?;
    }
    // Pending observations for the timed rounds, drawn up front so drawing is not timed.
    let pending: Vec<(usize, f64)> = (0..args.iters.max(1))
        .map(|i| {
            let k = i % 2;
            (k, f64::from(world.gen_range(0..=5u8)) / 5.0)
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed ^ 0x5eed);
    base.decide(&mut rng); // fit once so every clone warm-starts from a converged fit
    let mut us = Vec::with_capacity(pending.len());
    for &(k, v) in &pending {
        let mut t = base.clone();
        let start = Instant::now();
        t.observe(k, v)?;
        let d = t.decide(&mut rng);
        us.push(start.elapsed().as_nanos() as f64 / 1000.0);
        black_box(d);
    }
    let mut q = |p| report::quantile(&mut us, p).unwrap_or(f64::NAN);
    let (median, p99) = (q(0.5), q(0.99));
    print_figures(
        args.json,
        serde_json::json!({
            "median_us": median,
            "p99_us": p99,
            "strategy": strategy.name(),
            "estimator": estimator.name(),
            "history_per_skill": args.history,
            "iters": us.len(),
        }),
        || {
            format!(
                "teacher round ({} / {}, K = 2, {} observations per skill): median {median:.2} µs, p99 {p99:.2} µs over {} rounds",
                strategy.name(),
                estimator.name(),
                args.history,
                us.len()
            )
        },
    );
    Ok(())
}
