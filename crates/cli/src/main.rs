//! `coach`: the command-line face of the kitchen, the bots, the teacher and the study server.
//!
//! Each subcommand lives in its own module under `cmd/`; this file only parses and dispatches.

mod cmd;

use clap::{Parser, Subcommand};

/// Top-level command line.
#[derive(Parser)]
#[command(
    name = "coach",
    version,
    about = "COACH: cooperative robot teaching in the Overcooked kitchen"
)]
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
    /// The reference's observation encodings (lossless or featurized) of given states, as JSON.
    Encode(cmd::encode::Args),
    /// A random rollout printed as ASCII frames.
    Demo(cmd::demo::Args),
    /// The student-aware teacher as a line-oriented JSON service on stdin/stdout.
    Teacher(cmd::teacher::Args),
    /// Offline teaching experiment: teachers x scenarios x simulated students.
    TeachSim(cmd::teach_sim::Args),
    /// Play bot-against-bot episodes and write session logs.
    Play(cmd::play::Args),
    /// ONNX policies: `coach policy example --kind mlp|conv --out F` writes a seeded random one.
    Policy(cmd::policy::Args),
    /// Re-simulate a session log and check every recorded state, reward and event.
    Replay(cmd::replay::Args),
    /// Export a session log to another format (the reference's trajectory JSON).
    Export(cmd::export::Args),
    /// The study server: games in the browser against robots, over websockets, with session logs.
    Serve(cmd::serve::Args),
    /// Simulated players against a running server; prints tick lateness, state latency, memory.
    Loadtest(cmd::loadtest::Args),
    /// Study files and data: `coach study check FILE`, `export DATA OUT_DIR`, `simulate`, `report DATA --out DIR`.
    Study(cmd::study::Args),
    /// Behaviour cloning: train an MLP policy on recorded play and write it as ONNX.
    TrainBc(cmd::train_bc::Args),
    /// Model cards: `coach model-card make MODEL.onnx ...`, `check CARD...`, `table DIR`.
    ModelCard(cmd::model_card::Args),
    /// Carroll et al. 2019's cross-play table of the zoo's models: mean scores, 95% CIs, a bar chart.
    Crossplay(cmd::crossplay::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Rollout(a) => cmd::rollout::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Encode(a) => cmd::encode::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Teacher(a) => cmd::teacher::run(a),
        Command::TeachSim(a) => cmd::teach_sim::run(a),
        Command::Play(a) => cmd::play::run(a),
        Command::Policy(a) => cmd::policy::run(a),
        Command::Replay(a) => cmd::replay::run(a),
        Command::Export(a) => cmd::export::run(a),
        Command::Serve(a) => cmd::serve::run(a),
        Command::Loadtest(a) => cmd::loadtest::run(a),
        Command::Study(a) => cmd::study::run(a),
        Command::TrainBc(a) => cmd::train_bc::run(a),
        Command::ModelCard(a) => cmd::model_card::run(a),
        Command::Crossplay(a) => cmd::crossplay::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {}", report::Chain(e.as_ref()));
        std::process::exit(1);
    }
}
