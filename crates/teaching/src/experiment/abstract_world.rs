//! The abstract world: the task-agnostic simulated students of `teacher::sim` (scenarios sym,
//! asym, hetero, unlearnable, lazy), with the `oracle` reference teacher. Its files are
//! `teach-sim.json`, `teach-sim.csv` and `curves.{csv,svg,png}` (`docs/teaching/`).

use super::table::{opt, TEACHER_WIDTH};
use super::{Cell, World};
use serde_json::{json, Value};
use teacher::sim::{self, DecisionTimer, Scenario, SimConfig, SimTeacher, StudentRun, Summary};
use teacher::TeacherError;

/// The abstract world for one run of the experiment.
pub struct AbstractWorld {
    /// The scenarios, in table order.
    pub scenarios: Vec<Scenario>,
    /// The teachers, in row order.
    pub teachers: Vec<SimTeacher>,
    /// The initial phase, rounds and priors of every session.
    pub cfg: SimConfig,
    /// Students per scenario.
    pub students: u64,
    /// The first student's seed (students use seed..seed+students).
    pub seed: u64,
}

impl World for AbstractWorld {
    type Teacher = SimTeacher;
    type Run = StudentRun;
    type Extra = ();
    type Error = TeacherError;
    const JSON: &'static str = "teach-sim.json";
    const CURVES: &'static str = "curves";
    const PROGRESS: bool = true;

    fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    fn teachers(&self) -> &[SimTeacher] {
        &self.teachers
    }

    fn teacher_name(&self, teacher: SimTeacher) -> String {
        teacher.name()
    }

    fn section(&self, scenario: Scenario) -> String {
        scenario.name().to_string()
    }

    fn session<T: DecisionTimer>(
        &self,
        scenario: Scenario,
        teacher: SimTeacher,
        seed: u64,
        timer: &mut T,
    ) -> Result<StudentRun, TeacherError> {
        sim::run_student(scenario, teacher, &self.cfg, seed, timer)
    }

    fn summarise(&self, runs: &[StudentRun]) -> (Summary, ()) {
        (sim::summarize(runs), ())
    }

    fn preamble(&self, _secs: f64) -> String {
        let cfg = &self.cfg;
        format!(
            "teach-sim: {} students per scenario (seeds {}..{}), N = {} initial practices per skill, H = {} adaptive rounds, mu_gamma = {}, sigma_gamma = {}",
            self.students,
            self.seed,
            self.seed + self.students,
            cfg.init_per_skill,
            cfg.rounds,
            cfg.priors.mu_gamma,
            cfg.priors.sigma_gamma
        )
    }

    fn columns(&self) -> &'static [(&'static str, usize)] {
        &[
            ("teacher", TEACHER_WIDTH),
            ("final ± s.e.", 13),
            ("AULC", 5),
            ("mastery (hit)", 13),
            ("fast%", 5),
            ("fast%8", 6),
            ("MAE", 5),
            ("decide µs", 9),
        ]
    }

    fn row(&self, c: &Cell<Self>) -> Vec<String> {
        let s = &c.summary;
        vec![
            c.teacher.name(),
            format!("{:.3} ± {:.3}", s.final_reward.mean, s.final_reward.se),
            format!("{:.3}", s.aulc.mean),
            format!(
                "{:>6.1} ({:>3.0}%)",
                s.mastery_rounds.mean,
                100.0 * s.mastered
            ),
            opt(s.fast_share.map(|x| 100.0 * x), 0),
            opt(s.fast_share_early.map(|x| 100.0 * x), 0),
            opt(s.mae, 3),
            opt(c.median_decide_us, 1),
        ]
    }

    fn cell_json(&self, c: &Cell<Self>) -> Value {
        let s = &c.summary;
        json!({
            "scenario": c.scenario.name(),
            "teacher": c.teacher.name(),
            "students": s.students,
            "final_mean": s.final_reward.mean,
            "final_se": s.final_reward.se,
            "aulc": s.aulc.mean,
            "mastery_rounds": s.mastery_rounds.mean,
            "mastered_share": s.mastered,
            "fast_share": s.fast_share,
            "fast_share_first8": s.fast_share_early,
            "mae": s.mae,
            "median_decide_us": c.median_decide_us,
            "mean_curve": s.mean_curve,
        })
    }

    fn doc(&self, cells: Vec<Value>) -> Value {
        let cfg = &self.cfg;
        json!({
            "students": self.students,
            "seed": self.seed,
            "init_per_skill": cfg.init_per_skill,
            "rounds": cfg.rounds,
            "mu_gamma": cfg.priors.mu_gamma,
            "sigma_gamma": cfg.priors.sigma_gamma,
            "cells": cells,
        })
    }

    fn tables(&self, cells: &[Cell<Self>]) -> Vec<(String, String)> {
        let mut csv = String::from(
            "scenario,teacher,students,final_mean,final_se,aulc,mastery_rounds,mastered_share,fast_share,fast_share_first8,mae,median_decide_us\n",
        );
        for c in cells {
            let s = &c.summary;
            csv += &format!(
                "{},{},{},{:.6},{:.6},{:.6},{:.3},{:.4},{},{},{},{}\n",
                report::safe_cell(c.scenario.name()),
                report::safe_cell(&c.teacher.name()),
                s.students,
                s.final_reward.mean,
                s.final_reward.se,
                s.aulc.mean,
                s.mastery_rounds.mean,
                s.mastered,
                opt(s.fast_share, 4),
                opt(s.fast_share_early, 4),
                opt(s.mae, 4),
                opt(c.median_decide_us, 2),
            );
        }
        vec![("teach-sim.csv".to_string(), csv)]
    }

    fn curves_csv(&self) -> (&'static str, &'static str) {
        ("scenario,teacher,round,mean_eval_reward", "")
    }

    fn panel(&self, scenario: Scenario) -> (String, f64) {
        (
            format!("scenario: {}", scenario.name()),
            (self.cfg.init_per_skill * scenario.skills()) as f64,
        )
    }

    fn figure(&self) -> (String, &'static str) {
        (
            format!(
                "Mean evaluation reward with an unseen partner ({} students per scenario)",
                self.students
            ),
            "mean eval reward",
        )
    }
}
