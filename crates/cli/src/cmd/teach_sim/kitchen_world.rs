//! `coach teach-sim --world kitchen`: the teaching experiment with kitchen students. The teacher
//! picks a role each round, the simulated student plays it beside the robot on a real kitchen, and
//! v comes from the game (crate `teaching`); after every round the student plays the whole task
//! beside an unseen partner, and that game's soups (over a mastered student's) are the curve.
//!
//! It shares `Args`, `shared.rs` and the plots with the abstract world; scenarios keep their
//! abstract names (the same populations of rates and start levels, see `teaching::student`).
//! Arguments left at their abstract-world defaults get kitchen defaults (the teachers).

use super::shared::{self, opt, OutDir};
use super::{plot, Args};
use anyhow::{bail, Context};
use clap::Args as _;
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;
use teacher::sim::{self, MeanSe, Scenario, Summary};
use teacher::{EstimatorKind, Strategy};
use teaching::{KitchenRun, ReferenceCache, Role, SessionConfig};

/// Teachers of the kitchen world when `--teachers` is left at the abstract default.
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

/// A kitchen teacher: a strategy with an estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
struct KTeacher {
    strategy: Strategy,
    estimator: EstimatorKind,
}

impl KTeacher {
    fn parse(s: &str) -> anyhow::Result<KTeacher> {
        if s == "oracle" {
            bail!("--teachers: the kitchen world has no oracle (it would need the true gain of a game)");
        }
        let (name, est) = match s.split_once(':') {
            Some((n, e)) => (n, e.parse::<EstimatorKind>()?),
            None => (s, EstimatorKind::Filter),
        };
        Ok(KTeacher {
            strategy: name.parse().with_context(|| format!("--teachers: {s:?}"))?,
            estimator: est,
        })
    }

    fn name(&self) -> String {
        match self.estimator {
            EstimatorKind::Filter => self.strategy.name().to_string(),
            e => format!("{}:{}", self.strategy.name(), e.name()),
        }
    }
}

/// One (scenario, teacher) cell.
struct KCell {
    scenario: Scenario,
    teacher: KTeacher,
    summary: Summary,
    soups: MeanSe,
    ingredients_share: Option<f64>,
    mean_v: f64,
    median_decide_us: Option<f64>,
}

/// The default of one of `Args`'s options, as clap would fill it in.
fn default_of(id: &str) -> Vec<String> {
    let cmd = Args::augment_args(clap::Command::new("teach-sim"));
    let values: Vec<String> = cmd
        .get_arguments()
        .find(|a| a.get_id() == id)
        .map(|a| {
            a.get_default_values()
                .iter()
                .flat_map(|v| {
                    v.to_string_lossy()
                        .split(',')
                        .map(str::to_string)
                        .collect::<Vec<_>>()
                })
                .collect()
        })
        .unwrap_or_default();
    values
}

/// Runs the kitchen world.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let k = &args.kitchen;
    let teacher_names: Vec<String> = if args.teachers == default_of("teachers") {
        KITCHEN_TEACHERS.split(',').map(str::to_string).collect()
    } else {
        args.teachers.clone()
    };
    // 300 per scenario by default, as in the abstract world (about 8 CPU-minutes on teaching_kitchen).
    let students = args.students;
    if students == 0 {
        bail!("--students must be at least 1");
    }
    let teachers: Vec<KTeacher> = teacher_names
        .iter()
        .map(|t| KTeacher::parse(t))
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
    let priors = shared::priors(args)?;
    let base = SessionConfig {
        init_per_skill: args.init,
        rounds: args.rounds,
        priors,
        estimator: EstimatorKind::Filter,
        horizon: k.horizon,
        robot_expert: !k.plain_robot,
        eval_partner: k.eval_partner.clone(),
        reference_seeds: k.reference_seeds.max(1),
        eval_every_round: true,
    };
    let started = Instant::now();
    let cells = run_all(&kitchen, &scenarios, &teachers, &base, students, args)?;
    let elapsed = started.elapsed().as_secs_f64();
    print_tables(&scenarios, &cells, &base, students, args, elapsed);
    if let Some(dir) = &args.out_dir {
        write_outputs(dir, &scenarios, &cells, &base, students, args)?;
    }
    Ok(())
}

fn run_all(
    kitchen: &::kitchen::Kitchen,
    scenarios: &[Scenario],
    teachers: &[KTeacher],
    base: &SessionConfig,
    students: u64,
    args: &Args,
) -> anyhow::Result<Vec<KCell>> {
    let cache = ReferenceCache::new();
    let runs = shared::run_sessions(
        scenarios.len(),
        teachers.len(),
        students,
        args.threads,
        false,
        |(s, t, i), timer| {
            let cfg = SessionConfig {
                estimator: teachers[t].estimator,
                ..base.clone()
            };
            let seed = args.seed + i;
            teaching::run_session(
                kitchen,
                &cache,
                scenarios[s],
                teachers[t].strategy,
                &cfg,
                seed,
                timer,
            )
            .with_context(|| {
                format!(
                    "kitchen {} with {} on student seed {seed}",
                    scenarios[s],
                    teachers[t].name()
                )
            })
        },
    )?;
    let pairs = scenarios
        .iter()
        .flat_map(|&scenario| teachers.iter().map(move |&teacher| (scenario, teacher)));
    Ok(pairs
        .zip(runs)
        .map(|((scenario, teacher), r)| cell(scenario, teacher, &r.runs, &r.ns))
        .collect())
}

fn cell(scenario: Scenario, teacher: KTeacher, runs: &[KitchenRun], ns: &[u64]) -> KCell {
    let plain: Vec<_> = runs.iter().map(|r| r.run.clone()).collect();
    let soups: Vec<f64> = runs
        .iter()
        .map(|r| *r.eval_soups.last().unwrap_or(&f64::NAN))
        .collect();
    let (mut ing, mut practised) = (0usize, 0usize);
    for r in runs {
        for c in r.run.choices.iter().flatten() {
            practised += 1;
            ing += usize::from(*c == Role::Ingredients.index());
        }
    }
    let vs: Vec<f64> = runs.iter().flat_map(|r| r.v.iter().copied()).collect();
    KCell {
        scenario,
        teacher,
        summary: sim::summarize(&plain),
        soups: MeanSe::of(&soups),
        ingredients_share: (practised > 0).then(|| ing as f64 / practised as f64),
        mean_v: vs.iter().sum::<f64>() / vs.len().max(1) as f64,
        median_decide_us: shared::median_us(ns),
    }
}

fn print_tables(
    scenarios: &[Scenario],
    cells: &[KCell],
    base: &SessionConfig,
    students: u64,
    args: &Args,
    secs: f64,
) {
    let k = &args.kitchen;
    println!(
        "teach-sim --world kitchen: layout {}, {} students per scenario (seeds {}..{}), N = {}, H = {}, horizon {} steps, robot {}, unseen partner {}, {} reference games, {:.1} s",
        k.layout,
        students,
        args.seed,
        args.seed + students,
        base.init_per_skill,
        base.rounds,
        base.horizon,
        if base.robot_expert { "role experts" } else { "plain role bots" },
        base.eval_partner,
        base.reference_seeds,
        secs
    );
    println!("final = team soups with the unseen partner / a mastered student's with it (one game per student); AULC over rounds 1..; ing% = share of practice rounds on ingredients; fast% = on the faster-learning role");
    for sc in scenarios {
        println!("\n## kitchen {}", sc.name());
        shared::print_header(&[
            ("teacher", 16),
            ("final ± s.e.", 13),
            ("soups ± s.e.", 12),
            ("AULC", 5),
            ("ing%", 5),
            ("fast%", 5),
            ("fast%8", 6),
            ("mean v", 6),
            ("decide µs", 9),
        ]);
        for c in cells.iter().filter(|c| c.scenario == *sc) {
            let s = &c.summary;
            println!(
                "| {:<16} | {:>5.3} ± {:.3} | {:>5.2} ± {:.2} | {:>5.3} | {:>5} | {:>5} | {:>6} | {:>6.3} | {:>9} |",
                c.teacher.name(),
                s.final_reward.mean,
                s.final_reward.se,
                c.soups.mean,
                c.soups.se,
                s.aulc.mean,
                opt(c.ingredients_share.map(|x| 100.0 * x), 0),
                opt(s.fast_share.map(|x| 100.0 * x), 0),
                opt(s.fast_share_early.map(|x| 100.0 * x), 0),
                c.mean_v,
                opt(c.median_decide_us, 1),
            );
        }
    }
}

fn cell_json(c: &KCell) -> Value {
    let s = &c.summary;
    json!({
        "world": "kitchen",
        "scenario": c.scenario.name(),
        "teacher": c.teacher.name(),
        "students": s.students,
        "final_mean": s.final_reward.mean,
        "final_se": s.final_reward.se,
        "final_soups_mean": c.soups.mean,
        "final_soups_se": c.soups.se,
        "aulc": s.aulc.mean,
        "ingredients_share": c.ingredients_share,
        "fast_share": s.fast_share,
        "fast_share_first8": s.fast_share_early,
        "mean_v": c.mean_v,
        "median_decide_us": c.median_decide_us,
        "mean_curve": s.mean_curve,
    })
}

fn write_outputs(
    dir: &Path,
    scenarios: &[Scenario],
    cells: &[KCell],
    base: &SessionConfig,
    students: u64,
    args: &Args,
) -> anyhow::Result<()> {
    let out = OutDir::create(dir)?;
    let k = &args.kitchen;
    let doc = json!({
        "world": "kitchen",
        "layout": k.layout,
        "students": students,
        "seed": args.seed,
        "init_per_skill": base.init_per_skill,
        "rounds": base.rounds,
        "horizon": base.horizon,
        "robot": if base.robot_expert { "role experts" } else { "plain role bots" },
        "eval_partner": base.eval_partner,
        "reference_seeds": base.reference_seeds,
        "mu_gamma": base.priors.mu_gamma,
        "sigma_gamma": base.priors.sigma_gamma,
        "cells": cells.iter().map(cell_json).collect::<Vec<_>>(),
    });
    out.write(
        "teach-sim-kitchen.json",
        serde_json::to_string_pretty(&doc)?.as_bytes(),
    )?;
    let mut curves = String::from("world,scenario,teacher,round,mean_eval_score\n");
    for c in cells {
        for (r, y) in c.summary.mean_curve.iter().enumerate() {
            curves += &format!(
                "kitchen,{},{},{r},{y:.6}\n",
                c.scenario.name(),
                c.teacher.name()
            );
        }
    }
    out.write("curves-kitchen.csv", curves.as_bytes())?;
    let panels = scenarios
        .iter()
        .map(|sc| plot::Panel {
            title: format!("kitchen: {}", sc.name()),
            marker: Some((base.init_per_skill * 2) as f64),
            series: cells
                .iter()
                .filter(|c| c.scenario == *sc)
                .map(|c| plot::Series {
                    name: c.teacher.name(),
                    ys: c.summary.mean_curve.clone(),
                })
                .collect(),
        })
        .collect();
    let figure = plot::Figure {
        title: format!(
            "Kitchen students on {}, unseen partner ({students} per scenario)",
            k.layout
        ),
        x_label: "round".into(),
        y_label: "soups / mastered".into(),
        marker_label: "adaptive".into(),
        panels,
    };
    out.write_figure("curves-kitchen", &figure)?;
    eprintln!(
        "wrote teach-sim-kitchen.json, curves-kitchen.csv, curves-kitchen.svg, curves-kitchen.png to {}",
        out.path().display()
    );
    Ok(())
}
