//! `coach rollout`: replays a joint-action sequence through the kitchen and writes every state,
//! the rewards by agent and the events by agent as one JSON object, so other programs (and the Python
//! reference) can check the engine.
//!
//! This is an API boundary: bad input exits non-zero with a message naming the step and field.

use std::path::PathBuf;

use super::layout_args::KitchenArgs;

use anyhow::{bail, Context};
use kitchen::{joint_action_from_json, number_to_json, Event, StepInfo};
use serde_json::{json, Value};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The kitchen to roll out in.
    #[command(flatten)]
    pub kitchen: KitchenArgs,
    /// Start from this state (reference `to_dict` JSON) instead of the layout's start state.
    #[arg(long)]
    pub start_state: Option<PathBuf>,
    /// JSON array of joint actions, each a list with one `[dx, dy]` or `"interact"` per player.
    #[arg(long)]
    pub actions: PathBuf,
    /// Write the result here instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn read_json(path: &PathBuf, what: &str) -> anyhow::Result<Value> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read {what} file {}", path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("{what} file {} is not valid JSON", path.display()))
}

/// The events of one step as `[[name, agent], ...]`, in the reference's event order, then agent order.
pub fn events_json(info: &StepInfo, n: usize) -> Value {
    let mut out = Vec::new();
    for e in Event::ALL {
        for i in 0..n {
            if info.events[i].contains(e) {
                out.push(json!([e.name(), i]));
            }
        }
    }
    Value::Array(out)
}

/// Rewards by agent as a JSON list, spelled by [`number_to_json`] (non-finite ones as strings).
fn numbers_json(xs: &[f64]) -> Value {
    xs.iter().map(|x| number_to_json(*x)).collect()
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let kitchen = args.kitchen.load()?;
    let n = kitchen.num_players();
    let mut state = match &args.start_state {
        Some(path) => {
            let v = read_json(path, "start state")?;
            let mut s = kitchen
                .state_from_json(&v)
                .with_context(|| format!("start state {}", path.display()))?;
            kitchen.reserve(&mut s);
            s
        }
        None => kitchen.start_state(),
    };
    let actions_v = read_json(&args.actions, "actions")?;
    let Some(list) = actions_v.as_array() else {
        bail!(
            "actions file {}: expected a JSON array of joint actions",
            args.actions.display()
        );
    };
    let mut joints = Vec::with_capacity(list.len());
    for (t, a) in list.iter().enumerate() {
        joints.push(joint_action_from_json(a, n).map_err(|e| e.within(&format!("actions[{t}]")))?);
    }

    let mut states = vec![kitchen.state_to_json(&state)];
    let (mut sparse, mut shaped, mut events) = (Vec::new(), Vec::new(), Vec::new());
    let mut info = StepInfo::default();
    for joint in &joints {
        kitchen.step(&mut state, joint, &mut info);
        states.push(kitchen.state_to_json(&state));
        sparse.push(numbers_json(&info.sparse[..n]));
        shaped.push(numbers_json(&info.shaped[..n]));
        events.push(events_json(&info, n));
    }
    let out = json!({
        "states": states,
        "sparse_r_by_agent": sparse,
        "shaped_r_by_agent": shaped,
        "events": events,
    });
    let text = serde_json::to_string(&out)?;
    match &args.out {
        Some(path) => std::fs::write(path, text + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?,
        None => println!("{text}"),
    }
    Ok(())
}
