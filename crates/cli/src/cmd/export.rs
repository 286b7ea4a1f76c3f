//! `coach export`: turn a session log into another program's format, or a study into tables.
//!
//! `--to csv DATA OUT_DIR` gathers a study's data directory (`coach serve --data`) into one tidy CSV
//! table per kind (participants, games, steps, teacher decisions, surveys), as `coach study export`.
//!
//! `--to overcooked-ai` writes the Python reference's trajectory JSON (`AgentEvaluator.save_traj_as_json`,
//! kitchen-rules.md 3.2), which `AgentEvaluator.load_traj_from_json` reads. The log is verified by
//! replay first, and the states come from the replay, so a log written with `--state-every K > 1`
//! exports every state s_0..s_{T-1} all the same, and a divergent log is never exported.
//!
//! `--to human-trials-csv DATA OUT.csv` writes the reference's raw human-trials CSV, one row per step
//! of every game in DATA (a study's data directory, a directory of logs, or one log):
//! [`human_trials`].

mod human_trials;

use anyhow::{bail, Context};
use kitchen::{Kitchen, State};
use sessionlog::{Dynamics, Log, VerifySummary};
use std::path::{Path, PathBuf};
use trajectories::{trajectory_from_episodes, Episode};

/// Target formats.
#[derive(Copy, Clone, Debug, clap::ValueEnum)]
pub enum Format {
    /// The reference's trajectory JSON (one episode).
    OvercookedAi,
    /// A study's data directory as CSV tables, one per kind.
    Csv,
    /// The reference's raw human-trials CSV (one row per step, every game in DATA).
    HumanTrialsCsv,
}

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Output format.
    #[arg(long, value_enum)]
    to: Format,
    /// The session log to export (with `--to csv`: the study's data directory; with
    /// `--to human-trials-csv`: a study's data directory, a directory of logs or one log).
    file: PathBuf,
    /// Where to write the result (with `--to csv`: a directory for the tables).
    out: PathBuf,
}

/// A log read and verified by replay: the kitchen and every state s_0..s_T.
struct Replayed {
    log: Log,
    kitchen: Kitchen,
    states: Vec<State>,
    summary: VerifySummary,
}

/// Reads `path` and replays it from its header; a log that does not replay is an error.
fn replay(path: &Path) -> anyhow::Result<Replayed> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
    let log = sessionlog::read(&text).with_context(|| name.clone())?;
    let mut states = Vec::with_capacity(log.steps.len() + 1);
    let mut kitchen = None;
    let summary = sessionlog::verify_with(&log, |k, s| {
        kitchen.get_or_insert_with(|| k.clone());
        states.push(s.clone());
    })
    .with_context(|| format!("{name}: not exported, the log does not replay"))?;
    let kitchen = kitchen.context("replay produced no kitchen")?;
    Ok(Replayed {
        log,
        kitchen,
        states,
        summary,
    })
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.to {
        Format::Csv => super::study::export_tables(&args.file, &args.out),
        Format::HumanTrialsCsv => human_trials::run(&args.file, &args.out),
        Format::OvercookedAi => overcooked_ai(&args.file, &args.out),
    }
}

fn overcooked_ai(file: &Path, out: &Path) -> anyhow::Result<()> {
    let name = file.display().to_string();
    let Replayed {
        log,
        kitchen,
        mut states,
        summary,
    } = replay(file)?;
    if log.steps.is_empty() {
        bail!("{name}: the log has no steps, so there is no trajectory to export");
    }
    // The trajectory holds s_0..s_{T-1}: the state before each action, not the final one.
    states.pop();
    let n = log.steps.len();
    let episode = Episode {
        states,
        actions: log.steps.iter().map(|s| s.joint_action.clone()).collect(),
        rewards: log
            .steps
            .iter()
            .map(|s| s.sparse_r_by_agent.iter().sum())
            .collect(),
        dones: (0..n).map(|t| t + 1 == n).collect(),
    };
    let traj = trajectory_from_episodes(&kitchen, &[episode], log.header.horizon as u64);
    let json = serde_json::to_string(&traj.to_json())?;
    std::fs::write(out, json).with_context(|| format!("writing {}", out.display()))?;
    if log.header.dynamics == Dynamics::Old {
        eprintln!(
            "warning: {name} uses old dynamics, which the trajectory format cannot record: \
             rebuild the reference MDP with old_dynamics=True (overcooked_ai master only) to replay it"
        );
    }
    if !summary.complete() {
        eprintln!("warning: {name} is incomplete; exported the {n} steps it has");
    }
    println!(
        "exported {n} steps of {} (score {}) to {}",
        log.header.layout.name,
        sessionlog::num::show(summary.tally.sparse_total()),
        out.display()
    );
    Ok(())
}
