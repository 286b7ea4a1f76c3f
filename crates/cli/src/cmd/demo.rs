//! `coach demo`: a seeded random rollout printed as ASCII frames, the quickest way to see the
//! kitchen run (`coach demo --layout cramped_room --steps 20 --seed 0`).

use kitchen::{action_to_json, render_ascii, Action, StepInfo};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::layout_args::LayoutArgs;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The layout.
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Number of steps to play.
    #[arg(long, default_value_t = 20)]
    pub steps: u64,
    /// RNG seed for the random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let k = args.layout.load(false)?;
    let n = k.num_players();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut state = k.start_state();
    let mut info = StepInfo::default();
    println!("{} ({} players), seed {}\n", k.layout().name, n, args.seed);
    println!("{}", render_ascii(&k, &state));
    let (mut sparse, mut shaped) = (0.0, 0.0);
    for t in 0..args.steps {
        let joint: Vec<Action> = (0..n).map(|_| Action::ALL[rng.gen_range(0..6)]).collect();
        k.step(&mut state, &joint, &mut info);
        sparse += info.sparse_total(n);
        shaped += info.shaped_total(n);
        let acts: Vec<String> = joint
            .iter()
            .map(|a| action_to_json(*a).to_string())
            .collect();
        let events: Vec<String> = (0..n)
            .flat_map(|i| {
                info.events[i]
                    .iter()
                    .map(move |e| format!("{}:{}", e.name(), i + 1))
            })
            .collect();
        println!("step {}: actions {}", t + 1, acts.join(" "));
        if !events.is_empty() {
            println!("events: {}", events.join(", "));
        }
        println!("{}", render_ascii(&k, &state));
    }
    println!("total sparse reward {sparse}, shaped reward {shaped}");
    Ok(())
}
