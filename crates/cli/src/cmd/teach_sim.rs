//! `coach teach-sim`: the offline teaching experiment of `teaching::experiment`, run by the shell.
//! Every teacher meets the same seeded simulated students in every scenario; sessions run in
//! parallel on the cli's worker pool, and the command prints one table per scenario and optionally
//! writes the numbers (JSON, CSV) and learning-curve plots (SVG, PNG).
//!
//! The worlds (abstract students, or kitchen students with `--world kitchen`), their tables, JSON,
//! CSV and figure are the `teaching` crate's, pure. This module is what only a shell does:
//! `worlds.rs` builds a world from the arguments (finding the layout on disk), [`run_world`] runs
//! every (scenario, teacher, student) session with a clock on the decisions, and `shared.rs` has
//! the decision timer, the worker pool's progress bar and the output directory.

mod shared;
mod worlds;

use anyhow::Context;
use shared::{CellRuns, OutDir};
use std::time::Instant;
use teaching::experiment::{self, Cell, World};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Students per scenario (the same students for every teacher).
    #[arg(long, default_value_t = 300)]
    pub students: u64,
    /// First student seed; students use seeds seed..seed+students.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Adaptive rounds H after the initial phase.
    #[arg(long, default_value_t = 24)]
    pub rounds: usize,
    /// Initial interleaved practices per skill N.
    #[arg(long, default_value_t = 2)]
    pub init: usize,
    /// Comma-separated teachers; a strategy may carry `:map` to use estimator A; `oracle` is the
    /// greedy reference that knows the student. [default:
    /// thompson,thompson:map,drift,paper,paper-drift,round-robin,random,fully-assistive,oracle;
    /// kitchen world: thompson,drift,paper,round-robin,random,fully-assistive,random-actions]
    #[arg(long, value_delimiter = ',')]
    pub teachers: Option<Vec<String>>,
    /// Comma-separated scenarios (abstract world: sym, asym, hetero, unlearnable, lazy).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "sym,asym,hetero,unlearnable,lazy"
    )]
    pub scenarios: Vec<String>,
    /// Override the prior mean of the learning rate μ_γ (for calibration runs).
    #[arg(long)]
    pub mu_gamma: Option<f64>,
    /// Override the prior standard deviation of the learning rate σ_γ.
    #[arg(long)]
    pub sigma_gamma: Option<f64>,
    /// Worker threads (default: available parallelism).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write teach-sim.json, teach-sim.csv, curves.csv, curves.svg and curves.png here.
    #[arg(long)]
    pub out_dir: Option<std::path::PathBuf>,
    /// `--world kitchen` and its options (kitchen students; see teach_sim/worlds.rs).
    #[command(flatten)]
    pub kitchen: worlds::KitchenArgs,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.students == 0 {
        anyhow::bail!("--students must be at least 1");
    }
    if args.kitchen.is_kitchen() {
        run_world(&worlds::kitchen_world(&args)?, &args)
    } else {
        run_world(&worlds::abstract_world(&args)?, &args)
    }
}

/// The one runner: every (scenario, teacher, student) session on the cli's worker pool, then the
/// tables on stdout and, with `--out-dir`, the files.
fn run_world<W: World>(world: &W, args: &Args) -> anyhow::Result<()> {
    let (scenarios, teachers) = (world.scenarios(), world.teachers());
    let started = Instant::now();
    let runs = shared::run_sessions(
        scenarios.len(),
        teachers.len(),
        args.students,
        args.threads,
        W::PROGRESS,
        |(s, t, i), timer| {
            let seed = args.seed + i;
            world
                .session(scenarios[s], teachers[t], seed, timer)
                .with_context(|| {
                    format!(
                        "{} with {} on student seed {seed}",
                        world.section(scenarios[s]),
                        world.teacher_name(teachers[t])
                    )
                })
        },
    )?;
    let secs = started.elapsed().as_secs_f64();
    let runs = runs
        .into_iter()
        .map(|r: CellRuns<W::Run>| {
            let median = r.median_decide_us();
            (r.runs, median)
        })
        .collect();
    let cells = experiment::cells(world, runs);
    print!("{}", experiment::report(world, &cells, secs));
    if let Some(dir) = &args.out_dir {
        write_outputs(world, &OutDir::create(dir)?, &cells)?;
    }
    Ok(())
}

/// Writes the JSON, the world's tables, the curves CSV and the figure, then says which.
fn write_outputs<W: World>(world: &W, out: &OutDir, cells: &[Cell<W>]) -> anyhow::Result<()> {
    let files = experiment::files(world, cells)?;
    for (name, text) in &files {
        out.write(name, text.as_bytes())?;
    }
    out.write_figure(W::CURVES, &experiment::figure(world, cells))?;
    let mut names: Vec<String> = files.into_iter().map(|(name, _)| name).collect();
    names.extend(["svg", "png"].map(|ext| format!("{}.{ext}", W::CURVES)));
    eprintln!("wrote {} to {}", names.join(", "), out.path().display());
    Ok(())
}
