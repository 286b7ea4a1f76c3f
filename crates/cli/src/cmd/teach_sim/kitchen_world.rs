//! `coach teach-sim --world kitchen`: the teaching experiment with kitchen students. The teacher
//! picks a role each round, the simulated student plays it beside the robot on a real kitchen, and
//! v comes from the game (crate `teaching`); after every round the student plays the whole task
//! beside an unseen partner, and that game's soups (over a mastered student's) are the curve.
//!
//! It shares `Args`, the decision timer and the plots with the abstract world; scenarios keep their
//! abstract names (the same populations of rates and start levels, see `teaching::student`).
//! Arguments left at their abstract-world defaults get kitchen defaults (teachers, students).

use super::plot;
use super::{Args, Timer};
use anyhow::{bail, Context};
use clap::Args as _;
use serde_json::{json, Value};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use teacher::sim::{self, MeanSe, Scenario, Summary};
use teacher::{EstimatorKind, Priors, Strategy};
use teaching::{KitchenRun, ReferenceCache, Role, SessionConfig};

/// Teachers of the kitchen world when `--teachers` is left at the abstract default.
const KITCHEN_TEACHERS: &str =
    "thompson,drift,paper,round-robin,random,fully-assistive,random-actions";
/// Students per scenario when `--students` is left at the abstract default.
const KITCHEN_STUDENTS: u64 = 100;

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

/// A finished session with its decision times (ns).
type Finished = (KitchenRun, Vec<u64>);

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
    let students = if default_of("students") == [args.students.to_string()] {
        KITCHEN_STUDENTS
    } else {
        args.students
    };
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
    let mut priors = Priors::default();
    if let Some(m) = args.mu_gamma {
        priors.mu_gamma = m;
    }
    if let Some(s) = args.sigma_gamma {
        priors.sigma_gamma = s;
    }
    priors
        .validate()
        .map_err(anyhow::Error::msg)
        .context("prior overrides")?;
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
    let n = students as usize;
    let jobs: Vec<(usize, usize, u64)> = (0..scenarios.len())
        .flat_map(|s| (0..teachers.len()).flat_map(move |t| (0..n).map(move |i| (s, t, i as u64))))
        .collect();
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()))
        .max(1);
    let cache = ReferenceCache::new();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Finished>>> = Mutex::new(vec![None; jobs.len()]);
    let first_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                if j >= jobs.len() || first_error.lock().expect("no panics").is_some() {
                    break;
                }
                let (s, t, i) = jobs[j];
                let cfg = SessionConfig {
                    estimator: teachers[t].estimator,
                    ..base.clone()
                };
                let mut timer = Timer::default();
                let seed = args.seed + i;
                match teaching::run_session(
                    kitchen,
                    &cache,
                    scenarios[s],
                    teachers[t].strategy,
                    &cfg,
                    seed,
                    &mut timer,
                ) {
                    Ok(r) => results.lock().expect("no panics")[j] = Some((r, timer.ns)),
                    Err(e) => {
                        let ctx = format!(
                            "kitchen {} with {} on student seed {seed}",
                            scenarios[s],
                            teachers[t].name()
                        );
                        *first_error.lock().expect("no panics") =
                            Some(anyhow::Error::new(e).context(ctx));
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().expect("no panics") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("no panics").into_iter();
    let mut cells = Vec::new();
    for &scenario in scenarios {
        for &teacher in teachers {
            let mut runs = Vec::with_capacity(n);
            let mut ns = Vec::new();
            for _ in 0..n {
                let (r, t) = results
                    .next()
                    .flatten()
                    .context("a session produced no result")?;
                runs.push(r);
                ns.extend(t);
            }
            ns.sort_unstable();
            cells.push(cell(scenario, teacher, &runs, &ns));
        }
    }
    Ok(cells)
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
        median_decide_us: (!ns.is_empty()).then(|| ns[ns.len() / 2] as f64 / 1000.0),
    }
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".to_string(), |v| format!("{v:.digits$}"))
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
        println!(
            "| {:<16} | {:>13} | {:>12} | {:>5} | {:>5} | {:>5} | {:>6} | {:>6} | {:>9} |",
            "teacher",
            "final ± s.e.",
            "soups ± s.e.",
            "AULC",
            "ing%",
            "fast%",
            "fast%8",
            "mean v",
            "decide µs"
        );
        println!(
            "|{:-<18}|{:->15}|{:->14}|{:->7}|{:->7}|{:->7}|{:->8}|{:->8}|{:->11}|",
            "", "", "", "", "", "", "", "", ""
        );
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
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let write = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))
    };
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
    write(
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
    write("curves-kitchen.csv", curves.as_bytes())?;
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
    let scene = plot::layout(&figure);
    write("curves-kitchen.svg", plot::to_svg(&scene).as_bytes())?;
    write("curves-kitchen.png", &plot::to_png(&scene)?)?;
    eprintln!(
        "wrote teach-sim-kitchen.json, curves-kitchen.csv, curves-kitchen.svg, curves-kitchen.png to {}",
        dir.display()
    );
    Ok(())
}
