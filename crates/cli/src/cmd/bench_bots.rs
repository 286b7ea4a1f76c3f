//! `coach bench bots`: how fast a pair of bots plays, and how long the motion planner takes to build.
//!
//! Games are played with `bots::run_episode` in episodes of 400 steps (the reference horizon) from the
//! layout's start state, so agent resets and the runner's per-step bookkeeping are in the timing. The
//! planner build time is the median over many builds of the reference planner (`MotionPlanner::new`
//! with no counter goals, as the greedy agent uses it).

use std::time::Instant;

use anyhow::Context;
use bots::{Agent, MotionPlanner, Rng};
use kitchen::Kitchen;
use rand::SeedableRng;

use super::bench::{print_figures, quantile};
use super::rollout::LayoutArgs;

/// Steps per episode (the reference's default horizon).
const EPISODE: usize = 400;

/// Arguments of `coach bench bots`.
#[derive(clap::Args)]
pub struct Args {
    /// The layout.
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Comma-separated agent names, one per player (see `bots::NAMES`).
    #[arg(long, default_value = "greedy,greedy")]
    pub agents: String,
    /// Total steps to play.
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: u64,
    /// RNG seed of the first episode (episode i uses seed + i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How many planner builds the median build time is taken over.
    #[arg(long, default_value_t = 201)]
    pub builds: usize,
    /// Print one JSON line instead of a sentence.
    #[arg(long)]
    pub json: bool,
}

/// Runs the benchmark.
pub fn run(a: Args) -> anyhow::Result<()> {
    let kitchen = a.layout.load(false)?;
    let names: Vec<&str> = a.agents.split(',').map(str::trim).collect();
    anyhow::ensure!(
        names.len() == kitchen.num_players(),
        "--agents names {} agents but layout {} has {} players",
        names.len(),
        kitchen.layout().name,
        kitchen.num_players()
    );
    let mut agents: Vec<Box<dyn Agent>> = names
        .iter()
        .map(|n| bots::build(n, &kitchen).with_context(|| format!("agent {n:?}")))
        .collect::<anyhow::Result<_>>()?;

    let build_us = planner_build_us(&kitchen, a.builds.max(1));

    let start = Instant::now();
    let (mut played, mut episode, mut sparse) = (0u64, 0u64, 0.0);
    while played < a.steps {
        let horizon = EPISODE.min((a.steps - played) as usize);
        let mut rng = Rng::seed_from_u64(a.seed.wrapping_add(episode));
        let totals = bots::run_episode(
            &kitchen,
            &mut agents,
            kitchen.start_state(),
            horizon,
            &mut rng,
            |_, _, _, _, _| {},
        );
        played += horizon as u64;
        sparse += totals.sparse;
        episode += 1;
    }
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(sparse);
    let rate = played as f64 / seconds;
    print_figures(
        a.json,
        serde_json::json!({
            "layout": kitchen.layout().name, "agents": a.agents, "steps": played,
            "seconds": seconds, "steps_per_sec": rate, "planner_build_us": build_us,
        }),
        || {
            format!(
                "{}: {} for {played} steps in {seconds:.3} s = {:.2} M steps/s (mean score {:.1} per {EPISODE} steps); \
                 planner build {build_us:.1} us (median of {})",
                kitchen.layout().name,
                a.agents,
                rate / 1e6,
                sparse * EPISODE as f64 / played.max(1) as f64,
                a.builds.max(1),
            )
        },
    );
    Ok(())
}

/// Median wall time of building the reference motion planner, in microseconds.
fn planner_build_us(kitchen: &Kitchen, builds: usize) -> f64 {
    let mut times: Vec<f64> = (0..builds)
        .map(|_| {
            let t = Instant::now();
            let p = MotionPlanner::new(kitchen.layout(), &[]);
            let us = t.elapsed().as_secs_f64() * 1e6;
            std::hint::black_box(p);
            us
        })
        .collect();
    quantile(&mut times, 0.5)
}
