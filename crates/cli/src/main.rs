//! `coach`: the command-line face of the kitchen, the bots, the teacher and the study server.
//!
//! Each subcommand lives in its own module under `cmd/`; this file only parses and dispatches.

mod cmd;

use clap::{Parser, Subcommand};

/// Top-level command line.
#[derive(Parser)]
#[command(name = "coach", version, about = "COACH: cooperative robot teaching in the Overcooked kitchen")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// All subcommands.
#[derive(Subcommand)]
enum Command {
    /// Replay a joint-action sequence through the kitchen and print states, rewards and events as JSON.
    Rollout(cmd::rollout::Args),
    /// Benchmarks (kitchen stepping, bots).
    Bench(cmd::bench::Args),
    /// A random rollout printed as ASCII frames.
    Demo(cmd::demo::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Rollout(a) => cmd::rollout::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
