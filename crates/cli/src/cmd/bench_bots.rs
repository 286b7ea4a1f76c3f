//! `coach bench bots`: how fast a pair of bots plays, and how long the motion planner takes to build.
//!
//! Games are played with `bots::run_episode` in episodes of 400 steps (the reference horizon) from the
//! layout's start state, so agent resets and the runner's per-step bookkeeping are in the timing. The
//! planner build time is the median over many builds of the reference planner (`MotionPlanner::new`
//! with no counter goals, as the greedy agent uses it). The same games are then played a second
//! time by fresh agents whose every `act` call is timed (one clock read before and after, and a push
//! to a log), giving each agent's p50/p99 decision latency. The steps/s figure comes from the first,
//! untimed pass: at a few million steps per second the per-call clock reads and log pushes were a
//! third of what it measured. Agents may be `onnx:PATH` policies (write example ones with
//! `coach policy example`).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::Context;
use bots::{Agent, AgentRng, MotionPlanner};
use kitchen::{Action, Kitchen, State};
use rand::SeedableRng;

use super::bench_figures::print_figures;
use super::layout_args::LayoutArgs;

/// Steps per episode (the reference's default horizon).
const EPISODE: usize = 400;

/// Arguments of `coach bench bots`.
#[derive(clap::Args)]
pub struct Args {
    /// The layout.
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Comma-separated agent names, one per player (see `bots::NAMES`; also `plan:FILE`, `onnx:PATH`).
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
    let names = super::play::split_agents(&a.agents);
    anyhow::ensure!(
        names.len() == kitchen.num_players(),
        "--agents names {} agents but layout {} has {} players",
        names.len(),
        kitchen.layout().name,
        kitchen.num_players()
    );
    let files = super::play::files();
    let build = |wrap: Option<&[Arc<Mutex<Vec<f64>>>]>| -> anyhow::Result<Vec<Box<dyn Agent>>> {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let inner = bots::build_with(n, &kitchen, EPISODE as u32, &files)
                    .with_context(|| format!("agent {n:?}"))?;
                Ok(match wrap {
                    Some(logs) => Box::new(Timed {
                        inner,
                        ns: Arc::clone(&logs[i]),
                    }) as Box<dyn Agent>,
                    None => inner,
                })
            })
            .collect()
    };
    let mut agents = build(None)?;

    let build_us = planner_build_us(&kitchen, a.builds.max(1));

    let start = Instant::now();
    let (played, sparse) = play(&kitchen, &mut agents, a.steps, a.seed);
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(sparse);
    let rate = played as f64 / seconds;

    // The latency pass: the same games again, every decision timed.
    let capacity = a.steps.min(10_000_000) as usize;
    let logs: Vec<Arc<Mutex<Vec<f64>>>> = names
        .iter()
        .map(|_| Arc::new(Mutex::new(Vec::with_capacity(capacity))))
        .collect();
    let mut timed = build(Some(logs.as_slice()))?;
    let (_, timed_sparse) = play(&kitchen, &mut timed, a.steps, a.seed);
    anyhow::ensure!(
        timed_sparse == sparse,
        "the timed pass scored {timed_sparse}, the untimed one {sparse}: the agents are not deterministic"
    );
    for ag in agents.iter_mut().chain(timed.iter_mut()) {
        if let Some(why) = ag.take_failure() {
            anyhow::bail!("an agent fell back to STAY: {why}");
        }
    }
    let latency: Vec<serde_json::Value> = names
        .iter()
        .zip(&logs)
        .map(|(n, log)| {
            let mut ns = std::mem::take(&mut *log.lock().expect("lock"));
            serde_json::json!({
                "agent": n,
                "calls": ns.len(),
                "p50_us": report::quantile(&mut ns, 0.5).map_or(f64::NAN, |q| q / 1e3),
                "p99_us": report::quantile(&mut ns, 0.99).map_or(f64::NAN, |q| q / 1e3),
            })
        })
        .collect();
    let latency_text: Vec<String> = latency
        .iter()
        .map(|l| {
            format!(
                "{} p50 {:.2} us, p99 {:.2} us",
                l["agent"].as_str().unwrap_or(""),
                l["p50_us"].as_f64().unwrap_or(f64::NAN),
                l["p99_us"].as_f64().unwrap_or(f64::NAN)
            )
        })
        .collect();
    print_figures(
        a.json,
        serde_json::json!({
            "layout": kitchen.layout().name, "agents": a.agents, "steps": played,
            "seconds": seconds, "steps_per_sec": rate, "planner_build_us": build_us,
            "decision_latency": latency,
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
            ) + &format!("; decision latency: {}", latency_text.join("; "))
        },
    );
    Ok(())
}

/// Plays `steps` steps in episodes of [`EPISODE`] (episode i seeded `seed + i`); returns the steps
/// played and the total sparse reward.
fn play(kitchen: &Kitchen, agents: &mut [Box<dyn Agent>], steps: u64, seed: u64) -> (u64, f64) {
    let (mut played, mut episode, mut sparse) = (0u64, 0u64, 0.0);
    while played < steps {
        let horizon = EPISODE.min((steps - played) as usize);
        let mut rng = AgentRng::seed_from_u64(seed.wrapping_add(episode));
        let totals = bots::play_episode(kitchen, agents, kitchen.start_state(), horizon, &mut rng);
        played += horizon as u64;
        sparse += totals.sparse;
        episode += 1;
    }
    (played, sparse)
}

/// An agent whose every decision is timed, in nanoseconds.
struct Timed {
    inner: Box<dyn Agent>,
    ns: Arc<Mutex<Vec<f64>>>,
}

impl Agent for Timed {
    fn act(&mut self, kitchen: &Kitchen, state: &State, me: usize, rng: &mut AgentRng) -> Action {
        let t = Instant::now();
        let a = self.inner.act(kitchen, state, me, rng);
        let ns = t.elapsed().as_nanos() as f64;
        if let Ok(mut v) = self.ns.lock() {
            v.push(ns);
        }
        a
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn take_failure(&mut self) -> Option<String> {
        self.inner.take_failure()
    }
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
    report::quantile(&mut times, 0.5).unwrap_or(f64::NAN)
}
