//! `coach loadtest`: the options of `loadkit::loadtest`, run against a running `coach serve`, its
//! report (`loadkit::figures::Report`) printed as one JSON line (the engine and its figures are
//! documented there).

use loadkit::loadtest::{default_sources, Plan};
use std::net::SocketAddr;

/// Command-line options of `coach loadtest`.
#[derive(clap::Args)]
pub struct Args {
    /// Server address.
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// Concurrent games.
    #[arg(long, default_value_t = 10)]
    games: usize,
    /// Simulated people per game, each with their own session and socket (the server's `[game]
    /// humans` must name as many seats).
    #[arg(long, default_value_t = 1)]
    humans_per_game: usize,
    /// How long to run.
    #[arg(long, default_value_t = 30.0)]
    seconds: f64,
    /// Players join spread evenly over this many milliseconds, as real participants would not all press
    /// start in the same millisecond.
    #[arg(long, default_value_t = 2000)]
    ramp_ms: u64,
    /// Seed of the players' random keys (and of the fuzzed messages).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Abuse: anonymous `POST /api/session`s sent during the run (a session flood).
    #[arg(long, default_value_t = 0)]
    sessions: usize,
    /// Abuse: sockets that connect and send nothing, held for the run.
    #[arg(long, default_value_t = 0)]
    idle: usize,
    /// Abuse: sockets that send a request head one byte at a time, held for the run.
    #[arg(long, default_value_t = 0)]
    slow: usize,
    /// Milliseconds between a slow-header socket's bytes.
    #[arg(long, default_value_t = 2000)]
    slow_every_ms: u64,
    /// Abuse: websockets that each send 50 fuzzed messages.
    #[arg(long, default_value_t = 0)]
    fuzzers: usize,
    /// Once the abuse is under way, enter the study as a new participant and check a game starts.
    #[arg(long)]
    participant: bool,
    /// The server's process id: its CPU time over the run (`server_cpu`) and its open files come
    /// from /proc (without it there is no CPU figure, and open files come from `/metrics`).
    #[arg(long)]
    pid: Option<u32>,
    /// Players' connections come from this many loopback addresses, 127.0.0.1 upwards, so the
    /// server's per-address limits see many participants (0 = the system's choice). Default: 64
    /// when the server is on IPv4 loopback, else 0.
    #[arg(long)]
    sources: Option<usize>,
}

/// Runs the load test and prints its report as one JSON line.
pub fn run(args: Args) -> anyhow::Result<()> {
    let plan = Plan {
        addr: args.addr,
        games: args.games,
        humans_per_game: args.humans_per_game,
        seconds: args.seconds,
        ramp_ms: args.ramp_ms,
        seed: args.seed,
        sessions: args.sessions,
        idle: args.idle,
        slow: args.slow,
        slow_every_ms: args.slow_every_ms,
        fuzzers: args.fuzzers,
        participant: args.participant,
        pid: args.pid,
        sources: args.sources.unwrap_or_else(|| default_sources(args.addr)),
    };
    let report = super::serve::runtime()?.block_on(loadkit::loadtest::run(&plan))?;
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
