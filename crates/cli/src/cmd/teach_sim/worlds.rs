//! The two worlds of `teaching::experiment`, built from the command's arguments: the abstract
//! world's scenarios, teachers and priors, and the kitchen world's options (`--world kitchen`),
//! layout (found on disk here, in the shell) and teachers. Without `--teachers`, each world runs
//! its own teacher list.

use super::shared;
use super::Args;
use anyhow::{bail, Context};
use teacher::sim::{Scenario, SimConfig};
use teacher::EstimatorKind;
use teaching::experiment::{AbstractWorld, KitchenTeacher, KitchenWorld};
use teaching::{ReferenceCache, SessionConfig};

/// Teachers of the abstract world when `--teachers` is not given.
const TEACHERS: &str =
    "thompson,thompson:map,drift,paper,paper-drift,round-robin,random,fully-assistive,oracle";

/// Teachers of the kitchen world when `--teachers` is not given.
const KITCHEN_TEACHERS: &str =
    "thompson,drift,paper,round-robin,random,fully-assistive,random-actions";

/// Options of the kitchen world (ignored by the abstract world).
#[derive(clap::Args, Debug, Clone)]
pub struct KitchenArgs {
    /// Which students: `abstract` (teacher::sim) or `kitchen` (bots playing a kitchen).
    #[arg(long, default_value = "abstract", value_parser = ["abstract", "kitchen"])]
    pub world: String,
    /// Kitchen world: layout name or path.
    #[arg(long, default_value = "teaching_kitchen")]
    pub layout: String,
    /// Kitchen world: steps per round and per evaluation game.
    #[arg(long, default_value_t = 400)]
    pub horizon: usize,
    /// Kitchen world: the unseen evaluation partner, a bot name or `random-role` (the plain bot of
    /// a role drawn per game; training partners are the role experts).
    #[arg(long, default_value = "random-role")]
    pub eval_partner: String,
    /// Kitchen world: the robot plays the plain role bot instead of the role expert.
    #[arg(long)]
    pub plain_robot: bool,
    /// Kitchen world: reference games per expert mean (v's denominator, the evaluation's normaliser).
    #[arg(long, default_value_t = 5)]
    pub reference_seeds: u32,
}

impl KitchenArgs {
    /// Whether the kitchen world was asked for.
    pub fn is_kitchen(&self) -> bool {
        self.world == "kitchen"
    }
}

/// The abstract world: the scenarios, teachers and priors of `args`.
pub(super) fn abstract_world(args: &Args) -> anyhow::Result<AbstractWorld> {
    let scenarios = args
        .scenarios
        .iter()
        .map(|s| {
            s.parse::<Scenario>()
                .map_err(|e| anyhow::anyhow!("--scenarios: {e}"))
        })
        .collect::<Result<_, _>>()?;
    let teachers = shared::teacher_names(args, TEACHERS)
        .iter()
        .map(|t| t.parse().with_context(|| format!("--teachers: {t:?}")))
        .collect::<Result<_, _>>()?;
    let cfg = SimConfig {
        init_per_skill: args.init,
        rounds: args.rounds,
        priors: shared::priors(args)?,
    };
    Ok(AbstractWorld {
        scenarios,
        teachers,
        cfg,
        students: args.students,
        seed: args.seed,
    })
}

/// A kitchen teacher's name: a curriculum, optionally with `:estimator` (the filter by default).
fn kitchen_teacher(s: &str) -> anyhow::Result<KitchenTeacher> {
    if s == "oracle" {
        bail!(
            "--teachers: the kitchen world has no oracle (it would need the true gain of a game)"
        );
    }
    let (name, est) = match s.split_once(':') {
        Some((n, e)) => (n, e.parse::<EstimatorKind>()?),
        None => (s, EstimatorKind::Filter),
    };
    Ok(KitchenTeacher {
        strategy: name.parse().with_context(|| format!("--teachers: {s:?}"))?,
        estimator: est,
    })
}

/// The kitchen world: the teachers, scenarios, layout and partners of `args`, with the kitchen
/// compiled.
pub(super) fn kitchen_world(args: &Args) -> anyhow::Result<KitchenWorld> {
    let k = &args.kitchen;
    // 300 per scenario by default, as in the abstract world (about 8 CPU-minutes on
    // teaching_kitchen).
    let teachers: Vec<KitchenTeacher> = shared::teacher_names(args, KITCHEN_TEACHERS)
        .iter()
        .map(|t| kitchen_teacher(t))
        .collect::<Result<_, _>>()?;
    let scenarios: Vec<Scenario> = args
        .scenarios
        .iter()
        .map(|s| {
            s.parse::<Scenario>()
                .map_err(anyhow::Error::msg)
                .context("--scenarios")
        })
        .collect::<Result<_, _>>()?;
    let layout = layouts::find(&k.layout, &[]).with_context(|| format!("--layout {}", k.layout))?;
    let kitchen = ::kitchen::Kitchen::new(layout)
        .with_context(|| format!("compiling layout {}", k.layout))?;
    if kitchen.num_players() != 2 {
        bail!(
            "--layout {}: a teaching round needs a two-player kitchen, this one has {}",
            k.layout,
            kitchen.num_players()
        );
    }
    if k.horizon == 0 {
        bail!("--horizon must be at least 1");
    }
    if k.eval_partner != teaching::RANDOM_ROLE {
        bots::build(&k.eval_partner, &kitchen)
            .with_context(|| format!("--eval-partner {}", k.eval_partner))?;
    }
    let base = SessionConfig {
        init_per_skill: args.init,
        rounds: args.rounds,
        priors: shared::priors(args)?,
        estimator: EstimatorKind::Filter,
        horizon: k.horizon,
        robot_expert: !k.plain_robot,
        eval_partner: k.eval_partner.clone(),
        reference_seeds: k.reference_seeds.max(1),
        eval_every_round: true,
    };
    Ok(KitchenWorld {
        kitchen,
        cache: ReferenceCache::new(),
        scenarios,
        teachers,
        base,
        layout: k.layout.clone(),
        students: args.students,
        seed: args.seed,
    })
}
