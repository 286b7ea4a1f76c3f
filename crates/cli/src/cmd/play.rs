//! `coach play`: bot-against-bot episodes, written as session logs.
//!
//! Episodes run in parallel on the cli's worker pool (`pool.rs`: one scoped thread per core,
//! pulling episode indices in order; the first error stops it), but everything that reaches a file or stdout is independent of scheduling: episode `i`
//! is seeded from `(seed, i)` alone, each log is written by the thread that plays it, and summaries are
//! printed in episode order. So the same arguments give byte-identical logs and the same output.

use anyhow::{bail, Context};
use bots::{Agent, AgentRng};
use indicatif::{ProgressBar, ProgressStyle};
use kitchen::Kitchen;
use rand::SeedableRng;
use sessionlog::{EndReason, Header, Map, Recorder};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, IsTerminal};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Layout name (looked up in --layouts-dir, ./layouts, then the built-in set) or path.
    #[arg(long)]
    layout: String,
    /// One agent per player, comma-separated: a bot name (`greedy`, `random`, ... with optional
    /// `:key=value,...` parameters), `plan:FILE` (a JSON list of actions) or `onnx:PATH` (a policy,
    /// options after `?`: `onnx:bc.onnx?sample=argmax&temp=0.5`; docs/policies.md).
    #[arg(long)]
    agents: String,
    /// Cooking starts by itself at three ingredients (the reference's `old_dynamics=True`).
    #[arg(long)]
    old_dynamics: bool,
    /// Steps per episode.
    #[arg(long, default_value_t = 400)]
    horizon: u32,
    /// Number of episodes.
    #[arg(long, default_value_t = 1)]
    episodes: usize,
    /// Base seed; episode i uses `seed + i * 0x9E3779B97F4A7C15` (wrapping), so episode 0 uses `seed`.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where to write: the log file when --episodes is 1, else a directory of `episode-NNNN.jsonl`.
    #[arg(long)]
    out: PathBuf,
    /// Record the state every K steps (and after the last step).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    state_every: u32,
    /// Extra directory to look for layouts in (repeatable; searched first).
    #[arg(long)]
    layouts_dir: Vec<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// How `plan:` and `onnx:` files are read: from disk, relative to the working directory.
pub fn read_file(path: &str) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| e.to_string())
}

/// A file reader that parses each policy once (shared by every episode).
pub type Files = bots::Cached<bots::FileReader>;

/// A fresh [`Files`].
pub fn files() -> Files {
    bots::Cached::new(read_file as bots::FileReader)
}

/// The seed of episode `i`: `seed` for episode 0, then steps of the golden-ratio constant (the
/// ChaCha seeding hashes it, so neighbouring seeds still give unrelated games).
pub fn episode_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// Splits `--agents`; a piece with `=` and no `:` continues the previous agent's parameters, so
/// `greedy:hl_temp=1,ll_temp=2,random` is two agents.
pub fn split_agents(arg: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for piece in arg.split(',') {
        match out.last_mut() {
            Some(prev) if piece.contains('=') && !piece.contains(':') && prev.contains(':') => {
                prev.push(',');
                prev.push_str(piece);
            }
            _ => out.push(piece.trim().to_string()),
        }
    }
    out
}

/// Builds player `name` (`plan:FILE`, `onnx:PATH?...` or a bot name) for episodes of `horizon`.
fn build(
    name: &str,
    kitchen: &Kitchen,
    horizon: u32,
    files: &Files,
) -> anyhow::Result<Box<dyn Agent>> {
    bots::build_with(name, kitchen, horizon, files).with_context(|| format!("agent {name:?}"))
}

/// The log path of episode `i` of `n`.
fn log_path(out: &Path, i: usize, n: usize) -> PathBuf {
    if n == 1 {
        out.to_path_buf()
    } else {
        let width = (n - 1).to_string().len().max(4);
        out.join(format!("episode-{i:0width$}.jsonl"))
    }
}

/// Everything an episode needs, shared by the workers.
struct Plan<'a> {
    args: &'a Args,
    kitchen: &'a Kitchen,
    names: &'a [String],
    files: &'a Files,
}

/// Plays episode `i`, writes its log, and returns its summary line.
fn play_one(p: &Plan, i: usize, bar: &ProgressBar) -> anyhow::Result<String> {
    let args = p.args;
    let seed = episode_seed(args.seed, i);
    let start = p.kitchen.start_state();
    let mut header = Header::for_game(
        p.kitchen,
        Some(seed),
        p.names.to_vec(),
        args.horizon,
        args.state_every,
        &start,
    );
    let mut meta = Map::new();
    meta.insert("writer".into(), "coach play".into());
    meta.insert("episode".into(), i.into());
    meta.insert("episodes".into(), args.episodes.into());
    meta.insert("base_seed".into(), args.seed.into());
    header.meta = meta;
    let path = log_path(&args.out, i, args.episodes);
    let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    let mut rec = Recorder::new(BufWriter::new(file), &header)
        .with_context(|| format!("writing {}", path.display()))?;
    let mut agents = p
        .names
        .iter()
        .map(|n| build(n, p.kitchen, args.horizon, p.files))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut rng = AgentRng::seed_from_u64(seed);
    let mut failed: Option<std::io::Error> = None;
    let totals = bots::run_episode(
        p.kitchen,
        &mut agents,
        start,
        args.horizon as usize,
        &mut rng,
        |_, _, joint, info, after| {
            if failed.is_none() {
                failed = rec.step(p.kitchen, joint, info, after).err();
            }
            bar.inc(1);
        },
    );
    if let Some(e) = failed {
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    for (n, a) in p.names.iter().zip(agents.iter_mut()) {
        if let Some(why) = a.take_failure() {
            bail!("episode {i}: agent {n:?} fell back to STAY: {why}");
        }
    }
    rec.finish(EndReason::Horizon)
        .with_context(|| format!("writing {}", path.display()))?;
    let shaped: Vec<String> = totals
        .shaped_by_agent
        .iter()
        .map(|x| sessionlog::num::show(*x))
        .collect();
    Ok(format!(
        "episode {i}: score {}, soups {}, shaped by agent [{}], seed {seed}, log {}",
        sessionlog::num::show(totals.sparse),
        totals.soups,
        shaped.join(", "),
        path.display()
    ))
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let layout = layouts::find(&args.layout, &args.layouts_dir)?;
    let old = layout.old_dynamics || args.old_dynamics;
    let layout = layout.with_old_dynamics(old)?;
    let kitchen = Kitchen::new(layout)?;
    let names = split_agents(&args.agents);
    if names.len() != kitchen.num_players() {
        bail!(
            "--agents lists {} agents ({}), but layout {} has {} players",
            names.len(),
            names.join(", "),
            kitchen.layout().name,
            kitchen.num_players()
        );
    }
    // Build once now so a bad name or file fails before any thread starts.
    let files = files();
    for n in &names {
        build(n, &kitchen, args.horizon, &files)?;
    }
    if args.episodes > 1 {
        std::fs::create_dir_all(&args.out)
            .with_context(|| format!("creating directory {}", args.out.display()))?;
    }
    let bar = if std::io::stderr().is_terminal() {
        let total = args.episodes as u64 * args.horizon as u64;
        let style = ProgressStyle::with_template("{bar:40} {pos}/{len} steps, eta {eta}")
            .expect("static template");
        ProgressBar::new(total).with_style(style)
    } else {
        ProgressBar::hidden()
    };
    let plan = Plan {
        args: &args,
        kitchen: &kitchen,
        names: &names,
        files: &files,
    };
    // Finished summaries wait here until every earlier episode has printed.
    let printer = Mutex::new((0usize, BTreeMap::<usize, String>::new()));
    let played = super::pool::run(args.episodes, args.threads, |i| {
        let line = play_one(&plan, i, &bar)?;
        let mut pr = printer.lock().expect("lock");
        pr.1.insert(i, line);
        while let Some(line) = {
            let k = pr.0;
            pr.1.remove(&k)
        } {
            bar.suspend(|| println!("{line}"));
            pr.0 += 1;
        }
        Ok(())
    });
    bar.finish_and_clear();
    played?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agent_lists_keep_parameters_together() {
        assert_eq!(split_agents("greedy,random"), ["greedy", "random"]);
        assert_eq!(
            split_agents("greedy:hl_temp=1,ll_temp=2,plan:a.json"),
            ["greedy:hl_temp=1,ll_temp=2", "plan:a.json"]
        );
    }

    #[test]
    fn episode_zero_uses_the_base_seed_and_others_differ() {
        assert_eq!(episode_seed(42, 0), 42);
        let seeds: std::collections::HashSet<u64> =
            (0..1000).map(|i| episode_seed(42, i)).collect();
        assert_eq!(seeds.len(), 1000);
    }

    #[test]
    fn many_episodes_go_to_numbered_files() {
        let d = Path::new("runs");
        assert_eq!(log_path(d, 3, 1), Path::new("runs"));
        assert_eq!(log_path(d, 3, 10), Path::new("runs/episode-0003.jsonl"));
        assert_eq!(
            log_path(d, 7, 20_000),
            Path::new("runs/episode-00007.jsonl")
        );
    }
}
