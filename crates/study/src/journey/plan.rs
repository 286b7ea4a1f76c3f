//! What each game of the journey is: the pending [`GameRecord`] of an attempt (layout, seats,
//! robot, roles, seed) and, for a training round, the teacher's choice, rebuilt from the record's
//! observations with a draw seeded by (participant seed, round).

use super::{fnv1a, Journey, JourneyError};
use crate::pairing::Occupant;
use crate::record::*;
use crate::request::mix;
use rand::SeedableRng;
use teacher::{Phase, Teacher, TeacherConfig};
use teaching::{RobotPlan, Role};

/// Seed stream of the teacher's draws (kept apart from the robots' game seeds).
const TEACHER_STREAM: u64 = 0x7465_6163_6865_7200;

impl Journey {
    /// The pending record of attempt `attempt` at `slot`: who plays what, and the teacher's choice.
    pub(super) fn prepare(&self, slot: Slot, attempt: u32) -> Result<GameRecord, JourneyError> {
        let c = &self.config;
        let seed = mix(
            mix(self.record.seed, fnv1a(slot.name().as_bytes())),
            u64::from(attempt),
        );
        let log = format!("{}.{attempt}.jsonl", slot.name());
        let both = |s: &str| vec![s.to_string(), s.to_string()];
        let seat = |human: usize, h: &str, r: &str| {
            let mut roles = both(r);
            roles[human] = h.to_string();
            roles
        };
        let mut student = None;
        let (layout, horizon, human, robot, roles, decision) = match slot {
            Slot::Tutorial => {
                let t = &c.tutorial;
                (
                    t.layout.clone(),
                    t.steps,
                    t.human,
                    t.robot.clone(),
                    seat(t.human, "whole task", "partner"),
                    None,
                )
            }
            Slot::Evaluation { .. } => {
                let e = &c.evaluation;
                // Played with people, each of them does the whole task; robots help.
                let roles = match self.pairing().filter(|p| p.group_size() >= 2) {
                    Some(p) => p
                        .seats
                        .iter()
                        .map(|s| match s {
                            Occupant::Human => "whole task".to_string(),
                            Occupant::Robot(_) => "partner".to_string(),
                        })
                        .collect(),
                    None => seat(e.human, "whole task", "partner"),
                };
                (
                    e.layout.clone(),
                    e.steps,
                    e.human,
                    e.partner.clone(),
                    roles,
                    None,
                )
            }
            Slot::Training { game, round } => {
                let t = &c.training;
                let teacher_round = (game - 1) * t.rounds_per_game + (round - 1);
                let cond = self.condition().ok_or(JourneyError::NotAssigned)?;
                // In turn: member `student_of(round)` is taught; the others play beside them.
                let turn = self.training_group().map(|g| {
                    let k = crate::pairing::student_of(teacher_round + 1, g.members.len());
                    (g.members[k].clone(), g.seats[g.index], k == g.index)
                });
                if let Some((taught, me, false)) = turn {
                    // A partner round: the role comes with the shared game (`SharedGame`).
                    let n = self.pairing().map_or(2, |p| p.seats.len());
                    student = Some(taught);
                    let roles = vec!["partner".to_string(); n];
                    (
                        t.layout.clone(),
                        t.round_steps,
                        me,
                        String::new(),
                        roles,
                        None,
                    )
                } else {
                    let decision = match self.reuse_decision(slot) {
                        Some(d) => d,
                        None => self.decide(teacher_round)?,
                    };
                    let role = Role::from_index(decision.skill).unwrap_or(Role::Ingredients);
                    let me = turn.as_ref().map_or(t.human, |(_, me, _)| *me);
                    student = turn.map(|(taught, _, _)| taught);
                    let (robot, roles) = match cond.teacher.0.plan() {
                        // Alone or in turn, the robot is the one the teacher pairs with this role: it
                        // plays beside a student alone, and is the expert reference of v in turn.
                        RobotPlan::Practice => {
                            let n = self
                                .pairing()
                                .filter(|_| student.is_some())
                                .map_or(2, |p| p.seats.len());
                            let mut roles = vec![role.other().name().to_string(); n];
                            if let Some(mine) = roles.get_mut(me) {
                                *mine = role.name().to_string();
                            }
                            (
                                teaching::partner_for(role, cond.robot_expert).to_string(),
                                roles,
                            )
                        }
                        RobotPlan::FullyAssistive => (
                            cond.assist_robot.clone(),
                            seat(t.human, "free", "whole task"),
                        ),
                        RobotPlan::RandomActions => (
                            cond.random_robot.clone(),
                            seat(t.human, "whole task", "random"),
                        ),
                    };
                    (
                        t.layout.clone(),
                        t.round_steps,
                        me,
                        robot,
                        roles,
                        Some(decision),
                    )
                }
            }
        };
        Ok(GameRecord {
            slot,
            attempt,
            log,
            layout,
            horizon,
            human,
            robot,
            roles,
            seed,
            decision,
            student,
            partners: Vec::new(),
            started_ms: None,
            ended_ms: None,
            outcome: None,
        })
    }

    /// A retried round keeps the decision of its first attempt (the teacher saw nothing since).
    pub(super) fn reuse_decision(&self, slot: Slot) -> Option<DecisionRecord> {
        self.record
            .games
            .iter()
            .rev()
            .find(|g| g.slot == slot)
            .and_then(|g| g.decision.clone())
    }

    /// The teacher's choice for 0-based teaching round `round`, from the record's observations.
    pub(super) fn decide(&self, round: u32) -> Result<DecisionRecord, JourneyError> {
        let cond = self.condition().ok_or(JourneyError::NotAssigned)?;
        let mut teacher = Teacher::new(TeacherConfig {
            skills: Role::ALL.len(),
            strategy: cond.teacher.0.strategy(),
            estimator: cond.estimator.0,
            init_per_skill: cond.init_per_skill,
            priors: teacher::Priors::default(),
            role_weights: Vec::new(),
        })?;
        let mut observed = 0;
        for g in &self.record.games {
            if let (Some(d), Some(GameOutcome::Finished(r))) = (&g.decision, &g.outcome) {
                if let Some(v) = r.v {
                    teacher.observe(d.skill, v)?;
                    observed += 1;
                }
            }
        }
        let mut rng =
            bots::AgentRng::seed_from_u64(mix(self.record.seed ^ TEACHER_STREAM, u64::from(round)));
        let d = teacher.decide(&mut rng);
        Ok(DecisionRecord {
            teacher_round: round,
            skill: d.skill,
            role: Role::from_index(d.skill)
                .map_or("?", Role::name)
                .to_string(),
            plan: cond.teacher.0.plan().name().into(),
            phase: match d.phase {
                Phase::Initial => "initial",
                Phase::Adaptive => "adaptive",
                Phase::Fixed => "fixed",
            }
            .into(),
            p: d.p,
            observed,
        })
    }
}
