//! The kitchen world: the teaching experiment with kitchen students (`coach teach-sim --world
//! kitchen`). The teacher picks a role each round, the simulated student plays it beside the robot
//! on a real kitchen, and v comes from the game ([`crate::run_session`]); after every round the
//! student plays the whole task beside an unseen partner, and that game's soups (over a mastered
//! student's) are the curve.
//!
//! Scenarios keep their abstract names (the same populations of rates and start levels, see
//! [`crate::student`]).

use super::table::{opt, TEACHER_WIDTH};
use super::{Cell, World};
use crate::{Curriculum, KitchenRun, ReferenceCache, Role, SessionConfig, TeachingError};
use serde_json::{json, Value};
use teacher::sim::{self, DecisionTimer, MeanSe, Scenario, Summary};
use teacher::EstimatorKind;

/// A kitchen teacher: a curriculum (a strategy or a baseline) with an estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KitchenTeacher {
    /// The rounds' rule.
    pub strategy: Curriculum,
    /// The teacher's estimator.
    pub estimator: EstimatorKind,
}

impl KitchenTeacher {
    /// The name the tables and files use: the curriculum, with `:estimator` unless it is the
    /// default filter.
    pub fn name(&self) -> String {
        match self.estimator {
            EstimatorKind::Filter => self.strategy.name().to_string(),
            e => format!("{}:{}", self.strategy.name(), e.name()),
        }
    }
}

/// What a kitchen cell keeps beyond the common summary.
pub struct KitchenExtra {
    soups: MeanSe,
    ingredients_share: Option<f64>,
    mean_v: f64,
}

/// The kitchen world for one run of the experiment.
pub struct KitchenWorld {
    /// The compiled two-player kitchen every game is played on.
    pub kitchen: kitchen::Kitchen,
    /// The reference games behind v, shared by every session.
    pub cache: ReferenceCache,
    /// The scenarios, in table order.
    pub scenarios: Vec<Scenario>,
    /// The teachers, in row order.
    pub teachers: Vec<KitchenTeacher>,
    /// Every session's settings (each teacher sets its own estimator).
    pub base: SessionConfig,
    /// The layout's name, as given.
    pub layout: String,
    /// Students per scenario.
    pub students: u64,
    /// The first student's seed.
    pub seed: u64,
}

impl KitchenWorld {
    /// What the robot plays, in words.
    fn robot(&self) -> &'static str {
        if self.base.robot_expert {
            "role experts"
        } else {
            "plain role bots"
        }
    }
}

impl World for KitchenWorld {
    type Teacher = KitchenTeacher;
    type Run = KitchenRun;
    type Extra = KitchenExtra;
    type Error = TeachingError;
    const JSON: &'static str = "teach-sim-kitchen.json";
    const CURVES: &'static str = "curves-kitchen";
    const PROGRESS: bool = false;

    fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    fn teachers(&self) -> &[KitchenTeacher] {
        &self.teachers
    }

    fn teacher_name(&self, teacher: KitchenTeacher) -> String {
        teacher.name()
    }

    fn section(&self, scenario: Scenario) -> String {
        format!("kitchen {}", scenario.name())
    }

    fn session<T: DecisionTimer>(
        &self,
        scenario: Scenario,
        teacher: KitchenTeacher,
        seed: u64,
        timer: &mut T,
    ) -> Result<KitchenRun, TeachingError> {
        let cfg = SessionConfig {
            estimator: teacher.estimator,
            ..self.base.clone()
        };
        crate::run_session(
            &self.kitchen,
            &self.cache,
            scenario,
            teacher.strategy,
            &cfg,
            seed,
            timer,
        )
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
            ("teacher", TEACHER_WIDTH),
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
