//! `coach teach-sim`: the offline teaching experiment. Every teacher meets the same seeded simulated
//! students in every scenario; sessions run in parallel on scoped threads, and the command prints one
//! table per scenario and optionally writes the numbers (JSON, CSV) and learning-curve plots (SVG, PNG).
//!
//! Worlds: this file runs the abstract students (`teacher::sim`) through `World`; `--world kitchen`
//! hands the same `Args` to `kitchen_world.rs`. Both worlds run, time, print and write through
//! `shared.rs` (worker pool, decision timer, table headers, output files) and draw with `plot.rs`.
//! Another abstract-style world can be a `World` variant (name lookup in `World::parse`, its runner
//! in `World::run`); nothing else here knows which world it runs.

mod kitchen_world;
mod plot;
mod shared;

use anyhow::{bail, Context};
use serde_json::{json, Value};
use shared::{opt, OutDir, Timer};
use std::path::Path;
use teacher::sim::{self, Scenario, SimConfig, SimTeacher, StudentRun, Summary};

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
    /// greedy reference that knows the student.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "thompson,thompson:map,drift,paper,paper-drift,round-robin,random,fully-assistive,oracle"
    )]
    pub teachers: Vec<String>,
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
    /// `--world kitchen` and its options (kitchen students; see teach_sim/kitchen_world.rs).
    #[command(flatten)]
    pub kitchen: kitchen_world::KitchenArgs,
}

/// A family of scenarios with its own session runner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum World {
    /// Task-agnostic simulated students (teacher::sim).
    Abstract(Scenario),
}

impl World {
    /// Resolves a scenario name in any world.
    fn parse(name: &str) -> anyhow::Result<World> {
        match name.parse::<Scenario>() {
            Ok(s) => Ok(World::Abstract(s)),
            Err(e) => bail!("--scenarios: {e}"),
        }
    }

    fn name(&self) -> String {
        match self {
            World::Abstract(s) => s.name().to_string(),
        }
    }

    /// Runs one student's session.
    fn run(
        &self,
        who: SimTeacher,
        cfg: &SimConfig,
        seed: u64,
        timer: &mut Timer,
    ) -> anyhow::Result<StudentRun> {
        match self {
            World::Abstract(s) => Ok(sim::run_student(*s, who, cfg, seed, timer)?),
        }
    }

    /// Sub-skills per student (for the initial-phase marker in plots).
    fn skills(&self) -> usize {
        match self {
            World::Abstract(s) => s.skills(),
        }
    }
}

/// One (world, teacher) cell of the experiment.
struct Cell {
    world: World,
    teacher: SimTeacher,
    summary: Summary,
    median_decide_us: Option<f64>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.kitchen.is_kitchen() {
        return kitchen_world::run(&args);
    }
    if args.students == 0 {
        bail!("--students must be at least 1");
    }
    let worlds: Vec<World> = args
        .scenarios
        .iter()
        .map(|s| World::parse(s))
        .collect::<Result<_, _>>()?;
    let teachers: Vec<SimTeacher> = args
        .teachers
        .iter()
        .map(|t| t.parse().with_context(|| format!("--teachers: {t:?}")))
        .collect::<Result<_, _>>()?;
    let priors = shared::priors(&args)?;
    let cfg = SimConfig {
        init_per_skill: args.init,
        rounds: args.rounds,
        priors,
    };
    let cells = run_all(&worlds, &teachers, &cfg, &args)?;
    print_tables(&worlds, &cells, &cfg, &args);
    if let Some(dir) = &args.out_dir {
        write_outputs(dir, &worlds, &cells, &cfg, &args)?;
    }
    Ok(())
}

/// Runs every (world, teacher, student) session on scoped worker threads.
fn run_all(
    worlds: &[World],
    teachers: &[SimTeacher],
    cfg: &SimConfig,
    args: &Args,
) -> anyhow::Result<Vec<Cell>> {
    let runs = shared::run_sessions(
        worlds.len(),
        teachers.len(),
        args.students,
        args.threads,
        true,
        |(w, t, i), timer| {
            worlds[w]
                .run(teachers[t], cfg, args.seed + i, timer)
                .with_context(|| {
                    format!(
                        "{} with {} on student seed {}",
                        worlds[w].name(),
                        teachers[t],
                        args.seed + i
                    )
                })
        },
    )?;
    let pairs = worlds
        .iter()
        .flat_map(|&world| teachers.iter().map(move |&teacher| (world, teacher)));
    Ok(pairs
        .zip(runs)
        .map(|((world, teacher), r)| Cell {
            world,
            teacher,
            summary: sim::summarize(&r.runs),
            median_decide_us: r.median_decide_us(),
        })
        .collect())
}

fn print_tables(worlds: &[World], cells: &[Cell], cfg: &SimConfig, args: &Args) {
    println!(
        "teach-sim: {} students per scenario (seeds {}..{}), N = {} initial practices per skill, H = {} adaptive rounds, mu_gamma = {}, sigma_gamma = {}",
        args.students,
        args.seed,
        args.seed + args.students,
        cfg.init_per_skill,
        cfg.rounds,
        cfg.priors.mu_gamma,
        cfg.priors.sigma_gamma
    );
    for world in worlds {
        println!("\n## {}", world.name());
        shared::print_header(&[
            ("teacher", 16),
            ("final ± s.e.", 13),
            ("AULC", 5),
            ("mastery (hit)", 13),
            ("fast%", 5),
            ("fast%8", 6),
            ("MAE", 5),
            ("decide µs", 9),
        ]);
        for c in cells.iter().filter(|c| c.world == *world) {
            let s = &c.summary;
            println!(
                "| {:<16} | {:>5.3} ± {:.3} | {:>5.3} | {:>6.1} ({:>3.0}%) | {:>5} | {:>6} | {:>5} | {:>9} |",
                c.teacher.name(),
                s.final_reward.mean,
                s.final_reward.se,
                s.aulc.mean,
                s.mastery_rounds.mean,
                100.0 * s.mastered,
                opt(s.fast_share.map(|x| 100.0 * x), 0),
                opt(s.fast_share_early.map(|x| 100.0 * x), 0),
                opt(s.mae, 3),
                opt(c.median_decide_us, 1),
            );
        }
    }
}

fn cell_json(c: &Cell) -> Value {
    let s = &c.summary;
    json!({
        "scenario": c.world.name(),
        "teacher": c.teacher.name(),
        "students": s.students,
        "final_mean": s.final_reward.mean,
        "final_se": s.final_reward.se,
        "aulc": s.aulc.mean,
        "mastery_rounds": s.mastery_rounds.mean,
        "mastered_share": s.mastered,
        "fast_share": s.fast_share,
        "fast_share_first8": s.fast_share_early,
        "mae": s.mae,
        "median_decide_us": c.median_decide_us,
        "mean_curve": s.mean_curve,
    })
}

fn write_outputs(
    dir: &Path,
    worlds: &[World],
    cells: &[Cell],
    cfg: &SimConfig,
    args: &Args,
) -> anyhow::Result<()> {
    let out = OutDir::create(dir)?;
    let doc = json!({
        "students": args.students,
        "seed": args.seed,
        "init_per_skill": cfg.init_per_skill,
        "rounds": cfg.rounds,
        "mu_gamma": cfg.priors.mu_gamma,
        "sigma_gamma": cfg.priors.sigma_gamma,
        "cells": cells.iter().map(cell_json).collect::<Vec<_>>(),
    });
    out.write(
        "teach-sim.json",
        serde_json::to_string_pretty(&doc)?.as_bytes(),
    )?;
    let mut csv = String::from(
        "scenario,teacher,students,final_mean,final_se,aulc,mastery_rounds,mastered_share,fast_share,fast_share_first8,mae,median_decide_us\n",
    );
    let mut curves = String::from("scenario,teacher,round,mean_eval_reward\n");
    for c in cells {
        let s = &c.summary;
        csv += &format!(
            "{},{},{},{:.6},{:.6},{:.6},{:.3},{:.4},{},{},{},{}\n",
            c.world.name(),
            c.teacher.name(),
            s.students,
            s.final_reward.mean,
            s.final_reward.se,
            s.aulc.mean,
            s.mastery_rounds.mean,
            s.mastered,
            opt(s.fast_share, 4),
            opt(s.fast_share_early, 4),
            opt(s.mae, 4),
            opt(c.median_decide_us, 2),
        );
        for (r, y) in s.mean_curve.iter().enumerate() {
            curves += &format!("{},{},{r},{y:.6}\n", c.world.name(), c.teacher.name());
        }
    }
    out.write("teach-sim.csv", csv.as_bytes())?;
    out.write("curves.csv", curves.as_bytes())?;
    let panels: Vec<plot::Panel> = worlds
        .iter()
        .map(|w| plot::Panel {
            title: format!("scenario: {}", w.name()),
            marker: Some((cfg.init_per_skill * w.skills()) as f64),
            series: cells
                .iter()
                .filter(|c| c.world == *w)
                .map(|c| plot::Series {
                    name: c.teacher.name(),
                    ys: c.summary.mean_curve.clone(),
                })
                .collect(),
        })
        .collect();
    let figure = plot::Figure {
        title: format!(
            "Mean evaluation reward with an unseen partner ({} students per scenario)",
            args.students
        ),
        x_label: "round".into(),
        y_label: "mean eval reward".into(),
        marker_label: "adaptive".into(),
        panels,
    };
    out.write_figure("curves", &figure)?;
    eprintln!(
        "wrote teach-sim.json, teach-sim.csv, curves.csv, curves.svg, curves.png to {}",
        out.path().display()
    );
    Ok(())
}
