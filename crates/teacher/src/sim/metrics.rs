//! Aggregates student sessions into the numbers the experiment reports (notes §4.2): final reward
//! ± s.e., AULC, rounds to mastery (censored), share of rounds to the truly faster skill, estimation
//! error, and the mean learning curve.

use super::run::StudentRun;

/// Evaluation reward at which a student counts as having mastered the task.
pub const MASTERY: f64 = 0.7;
/// Number of early adaptive rounds for the "fast% early" metric.
pub const EARLY_ROUNDS: usize = 8;

/// Mean and standard error of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSe {
    /// Sample mean.
    pub mean: f64,
    /// Standard error of the mean (0 for fewer than two values).
    pub se: f64,
}

impl MeanSe {
    /// Mean and standard error of `xs` (NaN mean when empty).
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len() as f64;
        if xs.is_empty() {
            return MeanSe {
                mean: f64::NAN,
                se: f64::NAN,
            };
        }
        let mean = xs.iter().sum::<f64>() / n;
        let se = if xs.len() < 2 {
            0.0
        } else {
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (var / n).sqrt()
        };
        MeanSe { mean, se }
    }
}

/// The metrics of one teacher on one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Students aggregated.
    pub students: usize,
    /// Final evaluation reward with an unseen partner.
    pub final_reward: MeanSe,
    /// Mean of the evaluation curve over rounds 1..=total.
    pub aulc: MeanSe,
    /// Rounds until the evaluation reward first reaches MASTERY; censored at total + 1.
    pub mastery_rounds: MeanSe,
    /// Share of students who reached MASTERY within the session.
    pub mastered: f64,
    /// Share of adaptive-phase rounds given to the truly faster skill (None: the robot did everything).
    pub fast_share: Option<f64>,
    /// The same over the first EARLY_ROUNDS adaptive rounds.
    pub fast_share_early: Option<f64>,
    /// Mean |P̂ − P| (None for the oracle).
    pub mae: Option<f64>,
    /// Mean evaluation reward per round, index 0 = before teaching.
    pub mean_curve: Vec<f64>,
}

/// Aggregates runs (all from one teacher and one scenario, same session length).
pub fn summarize(runs: &[StudentRun]) -> Summary {
    let finals: Vec<f64> = runs
        .iter()
        .map(|r| *r.curve.last().unwrap_or(&f64::NAN))
        .collect();
    let aulc: Vec<f64> = runs
        .iter()
        .map(|r| {
            let after = &r.curve[1.min(r.curve.len())..];
            after.iter().sum::<f64>() / after.len().max(1) as f64
        })
        .collect();
    let mut mastered = 0usize;
    let mastery: Vec<f64> = runs
        .iter()
        .map(
            |r| match r.curve.iter().skip(1).position(|&x| x >= MASTERY) {
                Some(i) => {
                    mastered += 1;
                    (i + 1) as f64
                }
                None => r.curve.len() as f64,
            },
        )
        .collect();
    let share = |early: bool| -> Option<f64> {
        let mut hits = 0usize;
        let mut n = 0usize;
        for r in runs {
            let end = if early {
                (r.adaptive_start + EARLY_ROUNDS).min(r.choices.len())
            } else {
                r.choices.len()
            };
            for c in &r.choices[r.adaptive_start.min(end)..end] {
                let c = (*c)?;
                n += 1;
                hits += usize::from(c == r.fast_skill);
            }
        }
        (n > 0).then(|| hits as f64 / n as f64)
    };
    let maes: Vec<f64> = runs.iter().filter_map(|r| r.mae).collect();
    let len = runs.iter().map(|r| r.curve.len()).max().unwrap_or(0);
    let mean_curve = (0..len)
        .map(|i| {
            let xs: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.curve.get(i).copied())
                .collect();
            xs.iter().sum::<f64>() / xs.len().max(1) as f64
        })
        .collect();
    Summary {
        students: runs.len(),
        final_reward: MeanSe::of(&finals),
        aulc: MeanSe::of(&aulc),
        mastery_rounds: MeanSe::of(&mastery),
        mastered: mastered as f64 / runs.len().max(1) as f64,
        fast_share: share(false),
        fast_share_early: share(true),
        mae: (maes.len() == runs.len() && !maes.is_empty())
            .then(|| maes.iter().sum::<f64>() / maes.len() as f64),
        mean_curve,
    }
}
