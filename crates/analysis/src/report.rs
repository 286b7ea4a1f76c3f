//! A study's result from its participants' measures: per condition the scores with CIs, the share
//! who found the strategy, the human's share of the reward and the teacher's choices by round;
//! the first condition against each other one (Welch t, Mann-Whitney U, Hedges' g, the n for 80%
//! power). [`Report`] is `report.json`'s schema (issue 20); [`compute`] is pure.

use crate::stats::{self, describe, Describe};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Significance level of the power figure (one-sided).
pub const ALPHA: f64 = 0.05;
/// Power the sample size is computed for.
pub const POWER: f64 = 0.8;

/// One counted game of a participant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GameMeasure {
    /// Training: the round's number over the whole training (1-based; each round is one game);
    /// evaluation: the evaluation game's number.
    pub game: u32,
    /// `sparse_total` (20 a soup).
    pub score: f64,
    /// The human seat's `sparse_by_agent` over `sparse_total` (0 when the total is 0).
    pub human_share: f64,
    /// Whether the human used the efficient strategy in it.
    pub strategy: bool,
}

/// The teacher's choice before one training round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecisionMeasure {
    /// The round's number over the whole training (1-based).
    pub round: u32,
    /// The participant's role label in the round (`ingredients`, `delivery`, `free`, ...).
    pub role: String,
    /// The teacher's estimated P per skill before the round (skill name → E\[P\]).
    pub p: BTreeMap<String, f64>,
}

/// One participant's measures, with why they are left out, if they are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticipantMeasures {
    /// Participant id.
    pub participant: String,
    /// Condition name.
    pub condition: String,
    /// Why the participant does not count (`flagged`, `no complete evaluation`); `None`: counted.
    pub excluded: Option<String>,
    /// Every complete training game, in order.
    pub training: Vec<GameMeasure>,
    /// The last complete evaluation game.
    pub evaluation: Option<GameMeasure>,
    /// The teacher's decisions of the counted training games.
    pub decisions: Vec<DecisionMeasure>,
}

impl ParticipantMeasures {
    /// Whether any counted training game used the strategy.
    pub fn found_in_training(&self) -> bool {
        self.training.iter().any(|g| g.strategy)
    }

    /// Mean human share over the counted training games (`None` without any).
    pub fn training_share(&self) -> Option<f64> {
        (!self.training.is_empty()).then(|| {
            stats::mean(
                &self
                    .training
                    .iter()
                    .map(|g| g.human_share)
                    .collect::<Vec<_>>(),
            )
        })
    }
}

/// Mean and CI (no sd) of one training game's scores.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingGame {
    /// The training game (round) number.
    pub game: u32,
    /// Participants with a complete game of this number.
    pub n: usize,
    /// Mean score.
    pub mean: f64,
    /// Standard deviation, `None` below two.
    pub sd: Option<f64>,
    /// 95% Student-t CI, `None` below two.
    pub ci95: Option<[f64; 2]>,
}

/// Shares of a condition's participants who used the strategy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Strategy {
    /// In any complete training game.
    pub found_in_training: f64,
    /// In the evaluation.
    pub used_in_evaluation: f64,
}

/// The human's mean share of the team's reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HumanShare {
    /// Over participants' mean over their training games.
    pub training: f64,
    /// Over participants' evaluation games.
    pub evaluation: f64,
}

/// The teacher's choices before one training round, over a condition's participants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherRound {
    /// The round's number over the whole training.
    pub round: u32,
    /// How many participants had each role.
    pub roles: BTreeMap<String, usize>,
    /// Mean estimated P per skill.
    pub p: BTreeMap<String, f64>,
}

/// One condition's measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionReport {
    /// Condition name.
    pub name: String,
    /// Counted participants.
    pub n: usize,
    /// The evaluation scores.
    pub evaluation: Describe,
    /// Each training game's scores.
    pub training: Vec<TrainingGame>,
    /// Who found the strategy.
    pub strategy: Strategy,
    /// The human's share of the reward.
    pub human_share: HumanShare,
    /// The teacher's role and estimated P per skill, by round.
    pub teacher: Vec<TeacherRound>,
}

/// One test of the first condition against another.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TestReport {
    /// What is compared (`evaluation`).
    pub measure: String,
    /// The first condition.
    pub a: String,
    /// The other.
    pub b: String,
    /// `welch-t` or `mann-whitney-u`.
    pub test: String,
    /// `greater`: a > b.
    pub alternative: String,
    /// t or U (`None`: too few values or no spread).
    pub statistic: Option<f64>,
    /// Welch's degrees of freedom (Welch only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub df: Option<f64>,
    /// One-sided p.
    pub p: Option<f64>,
}

/// The effect of the first condition over another.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectReport {
    /// The first condition.
    pub a: String,
    /// The other.
    pub b: String,
    /// Hedges' g on the evaluation score.
    pub hedges_g: Option<f64>,
    /// Participants per condition for 80% power at α = 0.05 one-sided at g (`None`: g ≤ 0).
    pub n_per_condition_for_80pct_power: Option<u64>,
}

/// `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The study's name.
    pub study: String,
    /// Completed participants.
    pub participants: usize,
    /// Completed participants left out (flagged, skipped a game, no complete evaluation).
    pub excluded: usize,
    /// Per condition, in the study file's order.
    pub conditions: Vec<ConditionReport>,
    /// The first condition against each other, on the evaluation score.
    pub tests: Vec<TestReport>,
    /// Hedges' g and power, per pair of `tests`.
    pub effects: Vec<EffectReport>,
}

/// One round's role counts and P values, by skill.
type RoundTally = (BTreeMap<String, usize>, BTreeMap<String, Vec<f64>>);

fn share(flags: impl Iterator<Item = bool>) -> f64 {
    let v: Vec<f64> = flags.map(|b| if b { 1.0 } else { 0.0 }).collect();
    stats::mean(&v)
}

/// The report of `study` over completed participants `all` (condition order `conditions`).
pub fn compute(study: &str, conditions: &[String], all: &[ParticipantMeasures]) -> Report {
    let counted: Vec<&ParticipantMeasures> = all.iter().filter(|p| p.excluded.is_none()).collect();
    let of = |c: &str| -> Vec<&ParticipantMeasures> {
        counted
            .iter()
            .copied()
            .filter(|p| p.condition == c)
            .collect()
    };
    let eval_scores = |c: &str| -> Vec<f64> {
        of(c)
            .iter()
            .filter_map(|p| p.evaluation.as_ref().map(|g| g.score))
            .collect()
    };
    let mut reports = Vec::new();
    for c in conditions {
        let ps = of(c);
        let mut by_game: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
        for p in &ps {
            for g in &p.training {
                by_game.entry(g.game).or_default().push(g.score);
            }
        }
        let training = by_game
            .into_iter()
            .map(|(game, xs)| {
                let d = describe(&xs);
                TrainingGame {
                    game,
                    n: d.n,
                    mean: d.mean,
                    sd: d.sd,
                    ci95: d.ci95,
                }
            })
            .collect();
        let mut rounds: BTreeMap<u32, RoundTally> = BTreeMap::new();
        for p in &ps {
            for d in &p.decisions {
                let (roles, pp) = rounds.entry(d.round).or_default();
                *roles.entry(d.role.clone()).or_default() += 1;
                for (k, v) in &d.p {
                    pp.entry(k.clone()).or_default().push(*v);
                }
            }
        }
        let teacher = rounds
            .into_iter()
            .map(|(round, (roles, pp))| TeacherRound {
                round,
                roles,
                p: pp.into_iter().map(|(k, v)| (k, stats::mean(&v))).collect(),
            })
            .collect();
        let shares: Vec<f64> = ps.iter().filter_map(|p| p.training_share()).collect();
        let eval_shares: Vec<f64> = ps
            .iter()
            .filter_map(|p| p.evaluation.as_ref().map(|g| g.human_share))
            .collect();
        reports.push(ConditionReport {
            name: c.clone(),
            n: ps.len(),
            evaluation: describe(&eval_scores(c)),
            training,
            strategy: Strategy {
                found_in_training: share(ps.iter().map(|p| p.found_in_training())),
                used_in_evaluation: share(
                    ps.iter()
                        .map(|p| p.evaluation.as_ref().is_some_and(|g| g.strategy)),
                ),
            },
            human_share: HumanShare {
                training: stats::mean(&shares),
                evaluation: stats::mean(&eval_shares),
            },
            teacher,
        });
    }
    let mut tests = Vec::new();
    let mut effects = Vec::new();
    if let Some((first, rest)) = conditions.split_first() {
        let a = eval_scores(first);
        for other in rest {
            let b = eval_scores(other);
            let w = stats::welch_greater(&a, &b);
            let u = stats::mann_whitney_greater(&a, &b);
            let test = |name: &str, statistic, df, p| TestReport {
                measure: "evaluation".into(),
                a: first.clone(),
                b: other.clone(),
                test: name.into(),
                alternative: "greater".into(),
                statistic,
                df,
                p,
            };
            tests.push(test(
                "welch-t",
                w.as_ref().map(|w| w.statistic),
                w.as_ref().map(|w| w.df),
                w.as_ref().map(|w| w.p),
            ));
            tests.push(test(
                "mann-whitney-u",
                u.as_ref().map(|u| u.statistic),
                None,
                u.as_ref().map(|u| u.p),
            ));
            let g = stats::hedges_g(&a, &b);
            effects.push(EffectReport {
                a: first.clone(),
                b: other.clone(),
                hedges_g: g,
                n_per_condition_for_80pct_power: g
                    .and_then(|g| stats::n_for_power(g, ALPHA, POWER)),
            });
        }
    }
    Report {
        study: study.to_string(),
        participants: all.len(),
        excluded: all.len() - counted.len(),
        conditions: reports,
        tests,
        effects,
    }
}
