//! `coach replay`: re-simulate a session log and check every recorded state, reward and event.
//!
//! Exit status 0 means every record agrees with the replay (a log cut short is still "agrees so far",
//! reported as incomplete; `--require-complete` makes that a failure too). Otherwise the error names
//! the first divergent step and field and the exit status is 1.

use anyhow::{bail, Context};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The session log (JSON lines).
    file: PathBuf,
    /// Print the episode as ASCII frames while checking it.
    #[arg(long)]
    show: bool,
    /// Frames per second with --show (0: as fast as possible).
    #[arg(long, default_value_t = 8.0)]
    fps: f64,
    /// Fail (exit 1) when the log has no end record or its last line was cut off.
    #[arg(long)]
    require_complete: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let name = args.file.display().to_string();
    let text = std::fs::read_to_string(&args.file).with_context(|| format!("reading {name}"))?;
    let log = sessionlog::read(&text).with_context(|| name.clone())?;
    if !(args.fps >= 0.0 && args.fps.is_finite()) {
        bail!("--fps must be a non-negative number");
    }
    let delay = (args.fps > 0.0).then(|| Duration::from_secs_f64(1.0 / args.fps));
    let clear = std::io::stdout().is_terminal();
    let mut frame = 0usize;
    let mut score = 0.0;
    let summary = sessionlog::verify_with(&log, |kitchen, state| {
        if !args.show {
            return;
        }
        if frame > 0 {
            score += log.steps[frame - 1].sparse_r_by_agent.iter().sum::<f64>();
        }
        let mut out = std::io::stdout().lock();
        let head = if clear { "\x1b[2J\x1b[H" } else { "\n" };
        let _ = write!(
            out,
            "{head}{name}  step {frame}/{}  score {}\n{}\n",
            log.steps.len(),
            sessionlog::num::show(score),
            kitchen::render_ascii(kitchen, state)
        );
        let _ = out.flush();
        frame += 1;
        if let Some(d) = delay {
            std::thread::sleep(d);
        }
    })
    .with_context(|| name.clone())?;
    let t = &summary.tally;
    let shaped: Vec<String> = t
        .shaped_by_agent
        .iter()
        .map(|x| sessionlog::num::show(*x))
        .collect();
    let mut missing = Vec::new();
    if let Some(tr) = &log.truncated {
        missing.push(format!(
            "line {} was cut off after {} bytes",
            tr.line, tr.bytes
        ));
    }
    if log.end.is_none() {
        missing.push("no end record".to_string());
    }
    let status = match (&summary.end_reason, missing.is_empty()) {
        (Some(reason), true) => format!("complete (ended: {reason})"),
        _ => format!("INCOMPLETE: {}", missing.join("; ")),
    };
    println!(
        "ok: {name}: {} steps replayed, {} states checked, score {}, soups {}, shaped by agent [{}]; {status}",
        summary.steps,
        summary.states_checked,
        sessionlog::num::show(t.sparse_total()),
        t.soups,
        shaped.join(", "),
    );
    if args.require_complete && !summary.complete() {
        bail!("{name}: the log is incomplete ({})", missing.join("; "));
    }
    Ok(())
}
