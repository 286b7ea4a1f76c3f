//! `coach encode`: the Python reference's observation encodings of given states, as JSON.
//!
//! Reads a JSON array of states in the reference's `to_dict` form and writes one object
//! `{"kind": ..., "shape": [...], "encodings": [[player0, player1], ...]}` where each player's array is
//! nested exactly as numpy's `.tolist()` of the reference's array: lossless as integers indexed
//! `[x][y][channel]`, featurized as floats (the reference's feature vector is a float array). This is an
//! API boundary: bad input exits non-zero naming the file, the state index and the field.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use encodings::{Featurizer, Kind, Lossless};
use kitchen::{Kitchen, State};
use serde::Serialize;
use serde_json::Value;

use super::layout_args::KitchenArgs;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The kitchen whose states are encoded.
    #[command(flatten)]
    pub kitchen: KitchenArgs,
    /// JSON array of states in the reference's `to_dict` form.
    #[arg(long)]
    pub states: PathBuf,
    /// Which encoding.
    #[arg(long, value_enum)]
    pub kind: KindArg,
    /// The horizon the lossless urgency channel counts down to.
    #[arg(long, default_value_t = 400)]
    pub horizon: u32,
    /// How many closest pots the featurized encoding describes.
    #[arg(long, default_value_t = 2)]
    pub num_pots: usize,
    /// Write the result here instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The encodings as the command line spells them.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum KindArg {
    /// `lossless_state_encoding`: per player (width, height, 26).
    Lossless,
    /// `featurize_state`: per player num_players * (num_pots * 10 + 28) values.
    Featurized,
}

impl KindArg {
    /// The library's kind.
    pub fn kind(self) -> Kind {
        match self {
            KindArg::Lossless => Kind::Lossless,
            KindArg::Featurized => Kind::Featurized,
        }
    }
}

/// The document `coach encode` writes; `T` is one player's nested array.
#[derive(Serialize)]
struct Output<T> {
    kind: &'static str,
    shape: Vec<usize>,
    encodings: Vec<[T; 2]>,
}

/// One player's lossless array as `[x][y][channel]` integers.
type Grid = Vec<Vec<Vec<i32>>>;

/// Reads the states file: a JSON array of `to_dict` states, each checked against the kitchen.
pub fn read_states(kitchen: &Kitchen, path: &PathBuf) -> anyhow::Result<Vec<State>> {
    let file = path.display();
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read states file {file}"))?;
    let v: Value = serde_json::from_str(&text)
        .with_context(|| format!("states file {file} is not valid JSON"))?;
    let Value::Array(items) = v else {
        anyhow::bail!("states file {file}: expected a JSON array of states");
    };
    items
        .iter()
        .enumerate()
        .map(|(i, s)| {
            kitchen
                .state_from_json(s)
                .with_context(|| format!("states file {file}: state {i}"))
        })
        .collect()
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let kitchen = args.kitchen.load()?;
    let states = read_states(&kitchen, &args.states)?;
    let file = args.states.display().to_string();
    let at = |i: usize| format!("states file {file}: state {i}");
    let mut bytes = match args.kind {
        KindArg::Lossless => {
            let enc = Lossless::new(&kitchen, args.horizon)?;
            let [w, h, c] = enc.shape();
            let mut buf = vec![0i32; 2 * enc.len()];
            let mut encodings = Vec::with_capacity(states.len());
            for (i, s) in states.iter().enumerate() {
                enc.encode(s, &mut buf).with_context(|| at(i))?;
                let grid = |p: usize| -> Grid {
                    let flat = &buf[p * enc.len()..(p + 1) * enc.len()];
                    (0..w)
                        .map(|x| {
                            (0..h)
                                .map(|y| flat[(x * h + y) * c..(x * h + y + 1) * c].to_vec())
                                .collect()
                        })
                        .collect()
                };
                encodings.push([grid(0), grid(1)]);
            }
            serde_json::to_vec(&Output {
                kind: Kind::Lossless.name(),
                shape: enc.shape().to_vec(),
                encodings,
            })?
        }
        KindArg::Featurized => {
            let enc = Featurizer::new(&kitchen, args.num_pots)?;
            let n = enc.len();
            let mut buf = vec![0f32; 2 * n];
            let mut encodings = Vec::with_capacity(states.len());
            for (i, s) in states.iter().enumerate() {
                enc.encode(s, &mut buf).with_context(|| at(i))?;
                let player = |p: usize| -> Vec<f64> {
                    buf[p * n..(p + 1) * n].iter().map(|&v| v as f64).collect()
                };
                encodings.push([player(0), player(1)]);
            }
            serde_json::to_vec(&Output {
                kind: Kind::Featurized.name(),
                shape: enc.shape().to_vec(),
                encodings,
            })?
        }
    };
    bytes.push(b'\n');
    match &args.out {
        Some(path) => std::fs::write(path, &bytes)
            .with_context(|| format!("cannot write {}", path.display()))?,
        None => std::io::stdout().lock().write_all(&bytes)?,
    }
    Ok(())
}
