//! `coach teach-sim --world kitchen`: the teaching experiment with kitchen students. The teacher
//! picks a role each round, the simulated student plays it beside the robot on a real kitchen, and
//! v comes from the game (crate `teaching`); after every round the student plays the whole task
//! beside an unseen partner, and that game's soups (over a mastered student's) are the curve.
//!
//! It is a [`World`] run by the same runner as the abstract world; scenarios keep their
//! abstract names (the same populations of rates and start levels, see `teaching::student`).
//! Without `--teachers`, the kitchen world runs its own teacher list.

use super::shared::{self, opt, Timer};
use super::{Args, Cell, World};
use anyhow::{bail, Context};
use serde_json::{json, Value};
use teacher::sim::{self, MeanSe, Scenario, Summary};
use teacher::EstimatorKind;
use teaching::Curriculum;
use teaching::{KitchenRun, ReferenceCache, Role, SessionConfig};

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

/// A kitchen teacher: a curriculum (a strategy or a baseline) with an estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct KTeacher {
    strategy: Curriculum,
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

/// What a kitchen cell keeps beyond the common summary.
pub(super) struct KitchenExtra {
    soups: MeanSe,
    ingredients_share: Option<f64>,
    mean_v: f64,
}

/// The kitchen world for one run of the subcommand.
pub(super) struct KitchenWorld {
    kitchen: ::kitchen::Kitchen,
    cache: ReferenceCache,
    scenarios: Vec<Scenario>,
    teachers: Vec<KTeacher>,
    base: SessionConfig,
    layout: String,
    students: u64,
    seed: u64,
}

impl KitchenWorld {
    /// Parses the teachers, scenarios, layout and partners of `args` and compiles the kitchen.
    pub fn new(args: &Args) -> anyhow::Result<KitchenWorld> {
        let k = &args.kitchen;
        // 300 per scenario by default, as in the abstract world (about 8 CPU-minutes on
        // teaching_kitchen).
        let teachers: Vec<KTeacher> = shared::teacher_names(args, KITCHEN_TEACHERS)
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
        let layout =
            layouts::find(&k.layout, &[]).with_context(|| format!("--layout {}", k.layout))?;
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

    fn robot(&self) -> &'static str {
        if self.base.robot_expert {
            "role experts"
        } else {
            "plain role bots"
        }
    }
}

impl World for KitchenWorld {
    type Teacher = KTeacher;
    type Run = KitchenRun;
    type Extra = KitchenExtra;
    const JSON: &'static str = "teach-sim-kitchen.json";
    const CURVES: &'static str = "curves-kitchen";
    const PROGRESS: bool = false;

    fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    fn teachers(&self) -> &[KTeacher] {
        &self.teachers
    }

    fn teacher_name(&self, teacher: KTeacher) -> String {
        teacher.name()
    }

    fn section(&self, scenario: Scenario) -> String {
        format!("kitchen {}", scenario.name())
    }

    fn session(
        &self,
        scenario: Scenario,
        teacher: KTeacher,
        seed: u64,
        timer: &mut Timer,
    ) -> anyhow::Result<KitchenRun> {
        let cfg = SessionConfig {
            estimator: teacher.estimator,
            ..self.base.clone()
        };
        Ok(teaching::run_session(
            &self.kitchen,
            &self.cache,
            scenario,
            teacher.strategy,
            &cfg,
            seed,
            timer,
        )?)
    }

    fn summarise(&self, runs: &[KitchenRun]) -> (Summary, KitchenExtra) {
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
        let extra = KitchenExtra {
            soups: MeanSe::of(&soups),
            ingredients_share: (practised > 0).then(|| ing as f64 / practised as f64),
            mean_v: vs.iter().sum::<f64>() / vs.len().max(1) as f64,
        };
        (sim::summarize(&plain), extra)
    }

    fn preamble(&self, secs: f64) -> String {
        let base = &self.base;
        format!(
            "teach-sim --world kitchen: layout {}, {} students per scenario (seeds {}..{}), N = {}, H = {}, horizon {} steps, robot {}, unseen partner {}, {} reference games, {:.1} s\n\
             final = team soups with the unseen partner / a mastered student's with it (one game per student); AULC over rounds 1..; ing% = share of practice rounds on ingredients; fast% = on the faster-learning role",
            self.layout,
            self.students,
            self.seed,
            self.seed + self.students,
            base.init_per_skill,
            base.rounds,
            base.horizon,
            self.robot(),
            base.eval_partner,
            base.reference_seeds,
            secs
        )
    }

    fn columns(&self) -> &'static [(&'static str, usize)] {
        &[
            ("teacher", shared::TEACHER_WIDTH),
            ("final ± s.e.", 13),
            ("soups ± s.e.", 12),
            ("AULC", 5),
            ("ing%", 5),
            ("fast%", 5),
            ("fast%8", 6),
            ("mean v", 6),
            ("decide µs", 9),
        ]
    }

    fn row(&self, c: &Cell<Self>) -> Vec<String> {
        let (s, x) = (&c.summary, &c.extra);
        vec![
            c.teacher.name(),
            format!("{:.3} ± {:.3}", s.final_reward.mean, s.final_reward.se),
            format!("{:.2} ± {:.2}", x.soups.mean, x.soups.se),
            format!("{:.3}", s.aulc.mean),
            opt(x.ingredients_share.map(|v| 100.0 * v), 0),
            opt(s.fast_share.map(|v| 100.0 * v), 0),
            opt(s.fast_share_early.map(|v| 100.0 * v), 0),
            format!("{:.3}", x.mean_v),
            opt(c.median_decide_us, 1),
        ]
    }

    fn cell_json(&self, c: &Cell<Self>) -> Value {
        let (s, x) = (&c.summary, &c.extra);
        json!({
            "world": "kitchen",
            "scenario": c.scenario.name(),
            "teacher": c.teacher.name(),
            "students": s.students,
            "final_mean": s.final_reward.mean,
            "final_se": s.final_reward.se,
            "final_soups_mean": x.soups.mean,
            "final_soups_se": x.soups.se,
            "aulc": s.aulc.mean,
            "ingredients_share": x.ingredients_share,
            "fast_share": s.fast_share,
            "fast_share_first8": s.fast_share_early,
            "mean_v": x.mean_v,
            "median_decide_us": c.median_decide_us,
            "mean_curve": s.mean_curve,
        })
    }

    fn doc(&self, cells: Vec<Value>) -> Value {
        let base = &self.base;
        json!({
            "world": "kitchen",
            "layout": self.layout,
            "students": self.students,
            "seed": self.seed,
            "init_per_skill": base.init_per_skill,
            "rounds": base.rounds,
            "horizon": base.horizon,
            "robot": self.robot(),
            "eval_partner": base.eval_partner,
            "reference_seeds": base.reference_seeds,
            "mu_gamma": base.priors.mu_gamma,
            "sigma_gamma": base.priors.sigma_gamma,
            "cells": cells,
        })
    }

    fn tables(&self, _cells: &[Cell<Self>]) -> Vec<(String, String)> {
        Vec::new()
    }

    fn curves_csv(&self) -> (&'static str, &'static str) {
        ("world,scenario,teacher,round,mean_eval_score", "kitchen,")
    }

    fn panel(&self, scenario: Scenario) -> (String, f64) {
        (
            format!("kitchen: {}", scenario.name()),
            (self.base.init_per_skill * 2) as f64,
        )
    }

    fn figure(&self) -> (String, &'static str) {
        (
            format!(
                "Kitchen students on {}, unseen partner ({} per scenario)",
                self.layout, self.students
            ),
            "soups / mastered",
        )
    }
}
