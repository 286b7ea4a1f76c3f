//! `coach bench encode`: how many states per second coach encodes, beside the Python reference.
//!
//! One encoding is one state encoded for both players (what one call of the reference's
//! `lossless_state_encoding` or `featurize_state` returns). The states are `--states FILE` (`to_dict`
//! JSON) or, by default, one seeded episode of uniform random joint actions from the layout's start
//! state. coach encodes them over and over into one reused buffer for about `--seconds`; each pass over
//! the states is one timing sample. When a Python with overcooked_ai_py is given (`--python` or
//! `COACH_PYTHON`), `tests/python/encode_reference.py bench` times the reference on the same states in
//! the same run, and the ratio of the two rates is printed.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::Context;
use encodings::{Encoding, Featurizer, Lossless};
use kitchen::{Action, Kitchen, State, StepInfo};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

use super::bench_figures::print_figures;
use super::encode::{read_states, KindArg};
use super::layout_args::LayoutArgs;

/// Arguments of `coach bench encode`.
#[derive(clap::Args)]
pub struct Args {
    /// Which encoding.
    #[arg(long, value_enum, default_value = "featurized")]
    pub kind: KindArg,
    /// The layout.
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Use the old dynamics.
    #[arg(long)]
    pub old_dynamics: bool,
    /// States to encode (`to_dict` JSON array); default: one random-action episode.
    #[arg(long)]
    pub states: Option<PathBuf>,
    /// Steps of the default random-action episode (its states are the start and every step's).
    #[arg(long, default_value_t = 400)]
    pub steps: usize,
    /// RNG seed of the default episode.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The lossless horizon.
    #[arg(long, default_value_t = 400)]
    pub horizon: u32,
    /// The featurized pot count.
    #[arg(long, default_value_t = 2)]
    pub num_pots: usize,
    /// About how long each side is timed, in seconds.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Python with overcooked_ai_py for the reference's timing (default: `COACH_PYTHON`, else none).
    #[arg(long)]
    pub python: Option<String>,
    /// Print one JSON line instead of a sentence.
    #[arg(long)]
    pub json: bool,
}

/// Runs the benchmark.
pub fn run(a: Args) -> anyhow::Result<()> {
    let kitchen = a.layout.load(a.old_dynamics)?;
    let states = match &a.states {
        Some(path) => read_states(&kitchen, path)?,
        None => random_episode(&kitchen, a.steps, a.seed),
    };
    anyhow::ensure!(!states.is_empty(), "no states to encode");
    let (rate, pass_us) = match a.kind {
        KindArg::Lossless => time_coach(&Lossless::new(&kitchen, a.horizon)?, &states, a.seconds)?,
        KindArg::Featurized => {
            time_coach(&Featurizer::new(&kitchen, a.num_pots)?, &states, a.seconds)?
        }
    };
    let python = a
        .python
        .clone()
        .or_else(|| std::env::var("COACH_PYTHON").ok());
    let reference = match &python {
        Some(py) => Some(time_reference(py, &kitchen, &states, &a)?),
        None => None,
    };
    let kind = a.kind.kind().name();
    let ratio = reference.map(|r| rate / r);
    print_figures(
        a.json,
        serde_json::json!({
            "kind": kind, "layout": kitchen.layout().name, "states": states.len(),
            "encodings_per_sec": rate, "median_us_per_encoding": pass_us / states.len() as f64,
            "reference_encodings_per_sec": reference, "speedup": ratio,
        }),
        || {
            let base = format!(
                "{kind} on {}: {:.0} encodings/s ({:.2} us each, median pass over {} states)",
                kitchen.layout().name,
                rate,
                pass_us / states.len() as f64,
                states.len()
            );
            match (reference, ratio) {
                (Some(r), Some(x)) => {
                    format!(
                        "{base}; the Python reference: {r:.0} encodings/s; coach is {x:.0}x faster"
                    )
                }
                _ => format!("{base}; no Python reference timed (set --python or COACH_PYTHON)"),
            }
        },
    );
    Ok(())
}

/// States of one episode of uniform random joint actions from the start state.
fn random_episode(kitchen: &Kitchen, steps: usize, seed: u64) -> Vec<State> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = kitchen.start_state();
    let mut info = StepInfo::default();
    let mut out = vec![s.clone()];
    let n = kitchen.num_players();
    for _ in 0..steps {
        let joint: Vec<Action> = (0..n).map(|_| Action::ALL[rng.gen_range(0..6)]).collect();
        kitchen.step(&mut s, &joint, &mut info);
        out.push(s.clone());
    }
    out
}

/// coach's encodings per second over repeated passes, and the median pass time in microseconds.
fn time_coach(enc: &impl Encoding, states: &[State], seconds: f64) -> anyhow::Result<(f64, f64)> {
    let mut buf = vec![0f32; 2 * enc.player_len()];
    let mut passes = Vec::new();
    let start = Instant::now();
    loop {
        let t = Instant::now();
        for s in states {
            enc.encode_into(s, &mut buf)?;
            std::hint::black_box(&buf);
        }
        passes.push(t.elapsed().as_secs_f64() * 1e6);
        if start.elapsed().as_secs_f64() >= seconds {
            break;
        }
    }
    let total = start.elapsed().as_secs_f64();
    let rate = (passes.len() * states.len()) as f64 / total;
    Ok((rate, report::quantile(&mut passes, 0.5).unwrap_or(f64::NAN)))
}

/// The reference's encodings per second on the same states (one run of `encode_reference.py bench`).
fn time_reference(py: &str, kitchen: &Kitchen, states: &[State], a: &Args) -> anyhow::Result<f64> {
    let dir = std::env::temp_dir().join(format!("coach-bench-encode-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("states.json");
    let json: Vec<Value> = states.iter().map(|s| kitchen.state_to_json(s)).collect();
    std::fs::write(&path, serde_json::to_vec(&json)?)?;
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/encode_reference.py");
    let mut cmd = Command::new(py);
    cmd.arg(&script)
        .arg("bench")
        .args(["--layout", &kitchen.layout().name])
        .args([
            "--states",
            path.to_str().context("temporary path is not UTF-8")?,
        ])
        .args(["--kind", a.kind.kind().name()])
        .args(["--horizon", &a.horizon.to_string()])
        .args(["--num-pots", &a.num_pots.to_string()])
        .args(["--seconds", &a.seconds.to_string()]);
    if a.old_dynamics {
        cmd.arg("--old-dynamics");
    }
    let out = cmd
        .output()
        .with_context(|| format!("cannot run {py} {}", script.display()))?;
    let _ = std::fs::remove_dir_all(&dir);
    anyhow::ensure!(
        out.status.success(),
        "the Python reference failed on layout {} (it knows only its own layouts): {}",
        kitchen.layout().name,
        String::from_utf8_lossy(&out.stderr)
            .lines()
            .last()
            .unwrap_or("")
    );
    let v: Value =
        serde_json::from_slice(&out.stdout).context("the Python reference's output is not JSON")?;
    let done = v["states_encoded"].as_f64().context("states_encoded")?;
    let secs = v["seconds"].as_f64().context("seconds")?;
    Ok(done / secs)
}
