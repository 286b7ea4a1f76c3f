//! `coach policy example`: writes a seeded random ONNX policy that meets the contract
//! (docs/policies.md), for benchmarks and tries without outside files.
//!
//! `--kind mlp` is a 96-64-64-6 MLP over the featurized encoding (`--hidden` changes the hidden
//! widths); `--kind conv` is a small convolutional policy over the lossless grid of `--layout`
//! (transpose to NCHW, a 3×3 Conv with `--filters` filters + ReLU, Flatten, one Gemm to 6 logits).

use anyhow::Context;
use rand::SeedableRng;
use std::path::PathBuf;

use super::layout_args::LayoutArgs;

/// Arguments of `coach policy`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    which: Which,
}

#[derive(clap::Subcommand)]
enum Which {
    /// Write a seeded random policy file.
    Example(ExampleArgs),
}

/// Which example network.
#[derive(Clone, Copy, clap::ValueEnum)]
enum Kind {
    /// A featurized MLP (96 → hidden → 6).
    Mlp,
    /// A lossless conv policy for one layout.
    Conv,
}

/// Arguments of `coach policy example`.
#[derive(clap::Args)]
struct ExampleArgs {
    /// Which network.
    #[arg(long, value_enum)]
    kind: Kind,
    /// Where to write the .onnx file.
    #[arg(long)]
    out: PathBuf,
    /// Seed of the random weights.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Hidden widths of the MLP, comma-separated.
    #[arg(long, default_value = "64,64")]
    hidden: String,
    /// Filters of the conv policy's one convolution.
    #[arg(long, default_value_t = 8)]
    filters: usize,
    /// The layout whose grid the conv policy reads.
    #[command(flatten)]
    layout: LayoutArgs,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Which::Example(a) = args.which;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed);
    let seed = a.seed.to_string();
    let meta = [
        ("coach.example", "random weights"),
        ("coach.seed", seed.as_str()),
    ];
    let (bytes, what) = match a.kind {
        Kind::Mlp => {
            let mut widths = vec![96usize];
            for h in a.hidden.split(',').filter(|h| !h.trim().is_empty()) {
                widths.push(
                    h.trim()
                        .parse()
                        .with_context(|| format!("--hidden: {h:?} is not a width"))?,
                );
            }
            widths.push(6);
            let layers = policyfile::random_mlp(&widths, &mut rng);
            let shape: Vec<String> = widths.iter().map(|w| w.to_string()).collect();
            (
                policyfile::mlp(&layers, policyfile::Encoding::Featurized, &meta)?,
                format!("featurized MLP {}", shape.join("-")),
            )
        }
        Kind::Conv => {
            let k = a.layout.load(false)?;
            let conv =
                policyfile::Conv2d::random(k.width(), k.height(), a.filters.max(1), 3, &mut rng);
            let head = policyfile::random_mlp(&[conv.flat_len(), 6], &mut rng);
            (
                policyfile::conv(&conv, &head, &meta)?,
                format!(
                    "lossless conv policy for {} ({}×{}×26, {} filters 3×3, dense {}→6)",
                    k.layout().name,
                    k.width(),
                    k.height(),
                    conv.filters,
                    conv.flat_len()
                ),
            )
        }
    };
    std::fs::write(&a.out, &bytes).with_context(|| format!("writing {}", a.out.display()))?;
    println!("wrote {} ({} bytes): {what}", a.out.display(), bytes.len());
    Ok(())
}
