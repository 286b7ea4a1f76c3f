//! The participant's journey as a pure state machine over a [`StudyRecord`]:
//! landing → consent → instructions → tutorial → training rounds → evaluation → survey → complete,
//! or consent declined → declined.
//!
//! The record is the whole state: [`Journey::resume`] on a record read back from disk continues
//! exactly where the participant was. Decisions are made when a stage is entered and written into
//! the record (the teacher's choice for a training round is in the pending [`GameRecord`] before the
//! game is spawned), so a returning participant sees the same role, and a finished game is never
//! offered again. The teacher itself is rebuilt from the record's observations whenever it must
//! decide, with a draw seeded by (participant seed, round), so the record alone reproduces it.
//!
//! Split by concept: `event` holds what may happen and what is refused, `group` how a waiting
//! room's group shapes the journey (training in turn, a partner leaving, no partner at all), and
//! `plan` what each game is (who plays what, and the teacher's choice).

mod event;
mod group;
mod plan;

pub use event::{JourneyError, JourneyEvent};

use crate::config::{AttemptsRule, Condition, StudyConfig};
use crate::participant::Entry;
use crate::record::*;
use crate::request::{mix, GameRequest};
use crate::survey::check_answers;
use std::sync::Arc;

/// One participant's progress through the study.
#[derive(Clone, Debug)]
pub struct Journey {
    config: Arc<StudyConfig>,
    record: StudyRecord,
}

/// The aborted reason of a practice game the participant skipped.
pub const SKIPPED: &str = "skipped by the participant";

impl Journey {
    /// A new participant on the landing page.
    pub fn new(config: Arc<StudyConfig>, entry: &Entry, at: Millis) -> Journey {
        let seed = mix(
            config.study.seed,
            fnv1a(entry.participant.as_str().as_bytes()),
        );
        let record = StudyRecord {
            format: RECORD_FORMAT.into(),
            version: RECORD_VERSION,
            study: config.study.name.clone(),
            participant: entry.participant.clone(),
            prolific: entry.prolific.clone(),
            seed,
            created_ms: at,
            stage: Stage::Landing,
            stage_times: vec![StageTime {
                stage: Stage::Landing,
                at,
            }],
            consent: None,
            condition: None,
            games: Vec::new(),
            survey: None,
            completion: None,
            group: None,
        };
        Journey { config, record }
    }

    /// Continues from a stored record; refuses a record of another study or version, or one whose
    /// condition the study file no longer has.
    pub fn resume(config: Arc<StudyConfig>, record: StudyRecord) -> Result<Journey, JourneyError> {
        let bad = |reason: String| JourneyError::Record {
            participant: record.participant.to_string(),
            reason,
        };
        if record.format != RECORD_FORMAT || record.version != RECORD_VERSION {
            return Err(bad(format!(
                "format {:?} v{} is not {RECORD_FORMAT} v{RECORD_VERSION}",
                record.format, record.version
            )));
        }
        if record.study != config.study.name {
            return Err(bad(format!(
                "belongs to study {:?}, not {:?}",
                record.study, config.study.name
            )));
        }
        if let Some(a) = &record.condition {
            if config.condition(&a.condition).map(|(i, _)| i) != Some(a.index) {
                return Err(bad(format!(
                    "condition {:?} (index {}) is not in the study file",
                    a.condition, a.index
                )));
            }
        }
        Ok(Journey { config, record })
    }

    /// The record, to persist after every successful [`Journey::advance`] or [`Journey::assign`].
    pub fn record(&self) -> &StudyRecord {
        &self.record
    }

    /// The study file this journey follows.
    pub fn config(&self) -> &StudyConfig {
        &self.config
    }

    /// The current stage.
    pub fn stage(&self) -> &Stage {
        &self.record.stage
    }

    /// The participant's condition, once assigned.
    pub fn condition(&self) -> Option<&Condition> {
        let a = self.record.condition.as_ref()?;
        self.config.conditions.get(a.index)
    }

    /// Gives the participant their condition; the same one again is a no-op, a different one an error.
    pub fn assign(&mut self, a: Assignment) -> Result<(), JourneyError> {
        if a.participant != self.record.participant {
            return Err(JourneyError::BadAssignment(format!(
                "made for {}, not {}",
                a.participant, self.record.participant
            )));
        }
        if self.config.condition(&a.condition).map(|(i, _)| i) != Some(a.index) {
            return Err(JourneyError::BadAssignment(format!(
                "no condition {:?} at index {}",
                a.condition, a.index
            )));
        }
        match &self.record.condition {
            Some(have) if have.condition == a.condition => Ok(()),
            Some(have) => Err(JourneyError::AlreadyAssigned {
                have: have.condition.clone(),
                offered: a.condition,
            }),
            None => {
                self.record.condition = Some(a);
                Ok(())
            }
        }
    }

    /// Applies one event at time `at`; on error nothing changes.
    pub fn advance(&mut self, event: JourneyEvent, at: Millis) -> Result<Stage, JourneyError> {
        let mut next = self.clone();
        next.apply(event, at)?;
        *self = next;
        Ok(self.record.stage.clone())
    }

    /// After a server restart: if the current game was started but never ended, records it as
    /// aborted (`interrupted`) and offers the next attempt (or moves on). Returns the stage.
    pub fn interrupted(&mut self, at: Millis) -> Result<Stage, JourneyError> {
        match self.record.current_game() {
            Some(g) if g.started_ms.is_some() => {
                let log = g.log.clone();
                self.advance(
                    JourneyEvent::GameEnded {
                        log,
                        outcome: GameOutcome::Aborted {
                            reason: "interrupted".into(),
                        },
                    },
                    at,
                )
            }
            _ => Ok(self.record.stage.clone()),
        }
    }

    /// What game to spawn now, if the current stage is a game.
    pub fn game_request(&self) -> Option<GameRequest> {
        let g = self.record.current_game()?;
        Some(GameRequest::from_record(&self.config, &self.record, g))
    }

    /// Notes who plays the other seats of the current game `log` (from its log header, when it was
    /// spawned). Outside training (whose `robot` is the robot the teacher chose, and the reference
    /// of v), the record's `robot` becomes the robots really playing (comma-separated; empty when
    /// only people play with the participant).
    pub(crate) fn note_partners(&mut self, log: &str, partners: Vec<Partner>) {
        let Some(g) = self
            .record
            .games
            .last_mut()
            .filter(|g| g.outcome.is_none() && g.log == log)
        else {
            return;
        };
        if !matches!(g.slot, Slot::Training { .. }) && !partners.is_empty() {
            let robots: Vec<&str> = partners
                .iter()
                .filter(|p| p.kind == PartnerKind::Robot)
                .map(|p| p.name.as_str())
                .collect();
            g.robot = robots.join(",");
        }
        g.partners = partners;
    }

    /// The completion (code or redirect) once complete.
    pub fn completion(&self) -> Option<&Completion> {
        self.record.completion.as_ref()
    }

    fn apply(&mut self, event: JourneyEvent, at: Millis) -> Result<(), JourneyError> {
        let wrong = |e: &JourneyEvent, s: &Stage| JourneyError::WrongStage {
            event: e.name(),
            stage: s.name(),
        };
        let stage = self.record.stage.clone();
        match (&stage, event) {
            (Stage::Landing, JourneyEvent::Begin) => self.enter(Stage::Consent, at),
            (Stage::Consent, JourneyEvent::Consent { agreed }) => {
                if agreed && self.record.condition.is_none() {
                    return Err(JourneyError::NotAssigned);
                }
                self.record.consent = Some(Consent { agreed, at });
                self.enter(
                    if agreed {
                        Stage::Instructions
                    } else {
                        Stage::Declined
                    },
                    at,
                )
            }
            (Stage::Instructions, JourneyEvent::InstructionsDone) => {
                let first = if self.config.tutorial.enabled {
                    Slot::Tutorial
                } else {
                    Slot::Training { game: 1, round: 1 }
                };
                self.enter(first.stage(), at)
            }
            (s, JourneyEvent::GameStarted { log }) if s.slot().is_some() => {
                let g = self.current_mut(&log)?;
                if g.started_ms.is_some() {
                    return Err(JourneyError::AlreadyStarted(log));
                }
                g.started_ms = Some(at);
                Ok(())
            }
            (s, JourneyEvent::GameEnded { log, outcome }) if s.slot().is_some() => {
                self.end_game(log, outcome, at)
            }
            (Stage::Tutorial, JourneyEvent::TutorialSkipped) => self.skip_tutorial(at),
            (s, JourneyEvent::NoPartner { code }) if s.slot().is_some() => {
                self.no_partner(code, at)
            }
            (Stage::Training { .. }, JourneyEvent::Grouped { members, seats }) => {
                self.grouped(members, seats, at)
            }
            (s, JourneyEvent::SharedGame { seed, human, roles }) if s.slot().is_some() => {
                let g = self.unstarted("a shared game's settings")?;
                (g.seed, g.human, g.roles) = (seed, human, roles);
                Ok(())
            }
            (_, JourneyEvent::PartnerGone { reason }) => self.partner_gone(reason, at),
            (Stage::Survey, JourneyEvent::SurveySubmitted { answers }) => {
                check_answers(&self.config.survey, &answers)?;
                self.record.survey = Some(SurveyResponse { answers, at });
                self.enter(Stage::Complete, at)
            }
            (s, e) => Err(wrong(&e, s)),
        }
    }

    fn current_mut(&mut self, log: &str) -> Result<&mut GameRecord, JourneyError> {
        let expected = self.record.current_game().map(|g| g.log.clone());
        match self.record.games.last_mut() {
            Some(g) if g.outcome.is_none() && g.log == log => Ok(g),
            _ => Err(JourneyError::NotCurrentGame {
                got: log.to_string(),
                expected,
            }),
        }
    }

    fn end_game(
        &mut self,
        log: String,
        outcome: GameOutcome,
        at: Millis,
    ) -> Result<(), JourneyError> {
        let max_attempts = self.config.study.max_attempts;
        let rule = self.config.study.when_attempts_run_out.clone();
        let tasks = self.config.tutorial.tasks.len();
        // Attempts used at this slot: the participant's own play cut short or too little, this one
        // included; a game never started (or a round a partner left) uses none.
        let slot_now = self.record.current_game().map(|g| g.slot);
        let used_before = self
            .record
            .games
            .iter()
            .filter(|x| Some(x.slot) == slot_now)
            .filter(
                |x| matches!(&x.outcome, Some(o @ GameOutcome::Aborted { .. }) if !o.free_retry()),
            )
            .count();
        let g = self.current_mut(&log)?;
        // A partner round (no decision) teaches nothing and has no v.
        let decided = g.decision.is_some();
        if let (Slot::Training { .. }, GameOutcome::Finished(r), true) = (g.slot, &outcome, decided)
        {
            match r.v {
                None => {
                    return Err(JourneyError::Observation {
                        log,
                        reason: "no observation v".into(),
                    })
                }
                Some(v) if !(0.0..=1.0).contains(&v) => {
                    return Err(JourneyError::Observation {
                        log,
                        reason: format!("v = {v} is not in [0, 1]"),
                    })
                }
                Some(_) => {}
            }
        }
        // A game of several people that never started (or a round a partner left) is offered
        // again whatever the count: the others may be at fault. The participant's own game never
        // started uses an attempt, like one cut short, so asking for games and never playing
        // cannot go on without end. A practice game that left a checklist task undone is offered
        // again until it is done (or skipped, where the study allows it), unless it was never
        // started until its attempts ran out. When the attempts run out, the study's
        // `when_attempts_run_out` rule says what follows.
        let aborted = matches!(outcome, GameOutcome::Aborted { .. });
        let free = outcome.free_retry();
        let used = used_before + usize::from(aborted && !free);
        let exhausted = aborted && !free && used >= max_attempts as usize;
        let unchecked = g.slot == Slot::Tutorial
            && tasks > 0
            && !matches!(&outcome, GameOutcome::Finished(r) if r.tasks_done.len() >= tasks)
            && !(outcome.never_started() && exhausted);
        let retry =
            unchecked || (aborted && !exhausted) || (exhausted && rule == AttemptsRule::OfferAgain);
        g.started_ms.get_or_insert(at);
        g.ended_ms = Some(at);
        g.outcome = Some(outcome);
        let (slot, attempt) = (g.slot, g.attempt);
        if retry {
            let again = self.prepare(slot, attempt + 1)?;
            self.record.games.push(again);
            return Ok(());
        }
        if let (true, AttemptsRule::End(code)) = (exhausted, rule) {
            return self.end_early(code, slot, at);
        }
        let next = self.after(slot);
        self.enter(next, at)
    }

    /// Ends the journey with `code` because `slot`'s attempts ran out (`end:<code>`): the
    /// completion page says so, and `{code}` in the redirect is this code.
    fn end_early(&mut self, code: String, slot: Slot, at: Millis) -> Result<(), JourneyError> {
        self.enter(Stage::Complete, at)?;
        if let Some(c) = self.record.completion.as_mut() {
            let url = &self.config.completion.redirect_url;
            c.redirect_url = if url.contains("{code}") {
                url.replace("{code}", &code)
            } else {
                String::new()
            };
            c.code = code;
            c.attempts_ran_out = Some(slot.name());
        }
        Ok(())
    }

    /// When the participant may skip the practice game (`tutorial.skip_after_s` after it was first
    /// offered); `None` when the study does not allow it or the stage is not the tutorial.
    pub fn tutorial_skip_at(&self) -> Option<Millis> {
        let after_s = self.config.tutorial.skip_after_s?;
        if self.record.stage != Stage::Tutorial {
            return None;
        }
        let offered = self
            .record
            .stage_times
            .iter()
            .find(|s| s.stage == Stage::Tutorial)?
            .at;
        Some(offered.saturating_add(u64::from(after_s) * 1000))
    }

    /// Skips the practice game: its pending attempt is recorded as aborted (`skipped`).
    fn skip_tutorial(&mut self, at: Millis) -> Result<(), JourneyError> {
        let refuse = |why: String| JourneyError::Record {
            participant: self.record.participant.to_string(),
            reason: why,
        };
        let Some(from) = self.tutorial_skip_at() else {
            return Err(refuse(
                "this study does not allow skipping the practice game".into(),
            ));
        };
        if at < from {
            return Err(refuse(format!(
                "the practice game can be skipped in {} s",
                (from - at).div_ceil(1000)
            )));
        }
        let Some(g) = self.record.games.last_mut().filter(|g| g.outcome.is_none()) else {
            return Err(refuse("no practice game is pending".into()));
        };
        if g.started_ms.is_some() {
            return Err(refuse(
                "the practice game is being played; finish or leave it first".into(),
            ));
        }
        g.ended_ms = Some(at);
        g.outcome = Some(GameOutcome::Aborted {
            reason: SKIPPED.into(),
        });
        let next = self.after(Slot::Tutorial);
        self.enter(next, at)
    }
    /// The stage after `slot`'s game.
    fn after(&self, slot: Slot) -> Stage {
        let t = &self.config.training;
        let games = self.config.evaluation.games;
        match slot {
            Slot::Tutorial => Stage::Training { game: 1, round: 1 },
            Slot::Training { game, round } if round < t.rounds_per_game => Stage::Training {
                game,
                round: round + 1,
            },
            Slot::Training { game, .. } if game < t.games => Stage::Training {
                game: game + 1,
                round: 1,
            },
            Slot::Training { .. } => Stage::Evaluation { game: 1 },
            Slot::Evaluation { game } if game < games => Stage::Evaluation { game: game + 1 },
            Slot::Evaluation { .. } if self.config.survey.is_empty() => Stage::Complete,
            Slot::Evaluation { .. } => Stage::Survey,
        }
    }

    /// Records entering `stage`, preparing its game or its completion.
    fn enter(&mut self, stage: Stage, at: Millis) -> Result<(), JourneyError> {
        if let Some(slot) = stage.slot() {
            let g = self.prepare(slot, 1)?;
            self.record.games.push(g);
        }
        if stage == Stage::Complete {
            let c = &self.config;
            let code = if c.links.per_participant_codes && !c.links.secret.is_empty() {
                crate::links::completion_code(
                    &c.completion.code,
                    &c.links.secret,
                    self.record.participant.as_str(),
                )
            } else {
                c.completion.code.clone()
            };
            // `{code}` in the redirect is this participant's code (per-participant codes differ).
            let redirect_url = self.config.completion.redirect_url.replace("{code}", &code);
            self.record.completion = Some(Completion {
                code,
                redirect_url,
                at,
                fallback: None,
                attempts_ran_out: None,
            });
        }
        self.record.stage_times.push(StageTime {
            stage: stage.clone(),
            at,
        });
        self.record.stage = stage;
        Ok(())
    }
}

/// FNV-1a, 64 bit: a stable hash of an id (std's hasher is not stable across releases).
pub(super) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}
