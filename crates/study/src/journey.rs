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

use crate::config::{Condition, StudyConfig};
use crate::pairing::Seat;
use crate::participant::{Entry, ParticipantId};
use crate::record::*;
use crate::request::{mix, GameRequest};
use crate::survey::{check_answers, Answer, AnswerError};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use teacher::{Phase, Teacher, TeacherConfig};
use teaching::{RobotPlan, Role};

/// Something the participant (or the game server) did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum JourneyEvent {
    /// Left the landing page for the consent form.
    Begin,
    /// Answered the consent form (agreeing needs a condition: see [`Journey::assign`]).
    Consent {
        /// Whether they agreed.
        agreed: bool,
    },
    /// Finished reading the instructions.
    InstructionsDone,
    /// The server spawned the current game, writing to `log`.
    GameStarted {
        /// The current game's log name, as in its [`GameRequest`].
        log: String,
    },
    /// The current game ended.
    GameEnded {
        /// The current game's log name.
        log: String,
        /// How it ended.
        outcome: GameOutcome,
    },
    /// Skipped the practice game (allowed from `tutorial.skip_after_s` on, before an attempt starts).
    TutorialSkipped,
    /// Nobody came to play the current game with the participant, and the condition's fallback is
    /// `end:<code>`: the pending game is recorded aborted and the journey ends with this code (the
    /// server's event, from the waiting room).
    NoPartner {
        /// The fallback's completion code.
        code: String,
    },
    /// The waiting room grouped the participant to train in turn (`pairing.training = "in-turn"`,
    /// at the first training round; the server's event): the group, in seat order, and the player
    /// index each member plays.
    Grouped {
        /// The members, first arrival first (this participant among them).
        members: Vec<ParticipantId>,
        /// The player index of each member.
        seats: Vec<usize>,
    },
    /// The current game is shared by a group and was spawned with these settings (the server's
    /// event, before anyone starts it): its real robot seed, this participant's seat and the roles
    /// shown, which a partner round learns only from the student's choice.
    SharedGame {
        /// The shared game's seed.
        seed: u64,
        /// This participant's player index in it.
        human: usize,
        /// Role label per player index.
        roles: Vec<String>,
    },
    /// A member of the participant's in-turn group left for good (the server's event): they train
    /// alone with the robot teacher from now on. A no-op when there is no group or it broke up.
    PartnerGone {
        /// Why (the shared game's end reason).
        reason: String,
    },
    /// Submitted the questionnaire.
    SurveySubmitted {
        /// Answer by item id.
        answers: BTreeMap<String, Answer>,
    },
}

impl JourneyEvent {
    /// The event's name, for error messages.
    pub fn name(&self) -> &'static str {
        match self {
            JourneyEvent::Begin => "begin",
            JourneyEvent::Consent { .. } => "consent",
            JourneyEvent::InstructionsDone => "instructions-done",
            JourneyEvent::GameStarted { .. } => "game-started",
            JourneyEvent::GameEnded { .. } => "game-ended",
            JourneyEvent::TutorialSkipped => "tutorial-skipped",
            JourneyEvent::NoPartner { .. } => "no-partner",
            JourneyEvent::Grouped { .. } => "grouped",
            JourneyEvent::SharedGame { .. } => "shared-game",
            JourneyEvent::PartnerGone { .. } => "partner-gone",
            JourneyEvent::SurveySubmitted { .. } => "survey-submitted",
        }
    }
}

/// An event the journey refuses; the record is unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JourneyError {
    /// The event does not belong to the current stage (e.g. a second consent after training began).
    #[error("{event} is not expected at stage {stage}")]
    WrongStage {
        /// The event's name.
        event: &'static str,
        /// The current stage's name.
        stage: &'static str,
    },
    /// Agreeing to consent before a condition was assigned.
    #[error("consent needs a condition first (assign before recording consent)")]
    NotAssigned,
    /// A second, different condition for the same participant.
    #[error("participant already has condition {have:?}; refusing {offered:?}")]
    AlreadyAssigned {
        /// The condition they have.
        have: String,
        /// The one offered.
        offered: String,
    },
    /// An assignment naming a condition that is not in the study file, or for someone else.
    #[error("bad assignment: {0}")]
    BadAssignment(String),
    /// A game event for a game that is not the current one (already finished, or never offered).
    #[error("game {got:?} is not the current game{}", expected.as_ref().map(|e| format!(" ({e:?})")).unwrap_or_default())]
    NotCurrentGame {
        /// The log name given.
        got: String,
        /// The current game's log name, if any.
        expected: Option<String>,
    },
    /// `GameStarted` twice for one attempt (use [`Journey::interrupted`] after a restart).
    #[error("game {0:?} was already started")]
    AlreadyStarted(String),
    /// A finished training round without a usable observation v.
    #[error("training round {log:?}: {reason}")]
    Observation {
        /// The round's log name.
        log: String,
        /// Why v is unusable.
        reason: String,
    },
    /// Survey answers that do not fit the items.
    #[error(transparent)]
    Survey(#[from] AnswerError),
    /// The record does not fit this study file (another study, a condition since removed).
    #[error("record of {participant}: {reason}")]
    Record {
        /// The participant.
        participant: String,
        /// Why.
        reason: String,
    },
    /// The teacher could not be built or rejected an observation.
    #[error("teacher")]
    Teacher(#[from] teacher::TeacherError),
}

/// One participant's progress through the study.
#[derive(Clone, Debug)]
pub struct Journey {
    config: Arc<StudyConfig>,
    record: StudyRecord,
}

/// The aborted reason of a practice game the participant skipped.
pub const SKIPPED: &str = "skipped by the participant";

/// Seed stream of the teacher's draws (kept apart from the robots' game seeds).
const TEACHER_STREAM: u64 = 0x7465_6163_6865_7200;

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
        let tasks = self.config.tutorial.tasks.len();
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
        // A game never started (or a round a partner left) is offered again whatever the count:
        // only the participant's own play uses attempts. A
        // practice game that left a checklist task undone is offered again until it is done (or
        // skipped, where the study allows it).
        let unchecked = g.slot == Slot::Tutorial
            && tasks > 0
            && !matches!(&outcome, GameOutcome::Finished(r) if r.tasks_done.len() >= tasks);
        let retry = unchecked
            || matches!(outcome, GameOutcome::Aborted { .. })
                && (g.attempt < max_attempts || outcome.free_retry());
        g.started_ms.get_or_insert(at);
        g.ended_ms = Some(at);
        g.outcome = Some(outcome);
        let (slot, attempt) = (g.slot, g.attempt);
        if retry {
            let again = self.prepare(slot, attempt + 1)?;
            self.record.games.push(again);
            return Ok(());
        }
        let next = self.after(slot);
        self.enter(next, at)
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

    /// Ends the journey with the waiting room's `end:<code>` fallback: the pending game is recorded
    /// aborted ([`NO_PARTNER`]) and the participant goes to the completion page with `code`, without
    /// the survey.
    fn no_partner(&mut self, code: String, at: Millis) -> Result<(), JourneyError> {
        let refuse = |why: &str| JourneyError::Record {
            participant: self.record.participant.to_string(),
            reason: why.to_string(),
        };
        if code.trim().is_empty() {
            return Err(refuse("a no-partner end needs a completion code"));
        }
        let Some(g) = self.record.games.last_mut().filter(|g| g.outcome.is_none()) else {
            return Err(refuse("no game is pending"));
        };
        if g.started_ms.is_some() {
            return Err(refuse(
                "the game is being played; a no-partner end is only for a game nobody started",
            ));
        }
        let fallback = crate::pairing::Fallback::End(code.clone()).to_string();
        g.ended_ms = Some(at);
        g.outcome = Some(GameOutcome::Aborted {
            reason: format!("{NO_PARTNER}nobody came in time; the fallback is {fallback}"),
        });
        self.enter(Stage::Complete, at)?;
        if let Some(c) = self.record.completion.as_mut() {
            c.code = code;
            // `{code}` in the redirect is the fallback's code; a redirect without `{code}` would hand
            // over the study's own code, so the page shows the fallback's code and sends nobody.
            let url = &self.config.completion.redirect_url;
            c.redirect_url = if url.contains("{code}") {
                url.replace("{code}", &c.code)
            } else {
                String::new()
            };
            c.fallback = Some(fallback);
        }
        Ok(())
    }

    /// The pending game, refused when there is none or it is being played (`what` is refused).
    fn unstarted(&mut self, what: &str) -> Result<&mut GameRecord, JourneyError> {
        let participant = self.record.participant.to_string();
        let refuse = |reason: String| JourneyError::Record {
            participant: participant.clone(),
            reason,
        };
        match self.record.games.last_mut() {
            Some(g) if g.outcome.is_none() && g.started_ms.is_none() => Ok(g),
            Some(g) if g.outcome.is_none() => {
                Err(refuse(format!("{what}: game {:?} is being played", g.log)))
            }
            _ => Err(refuse(format!("{what}: no game is pending"))),
        }
    }

    /// Prepares the pending game again (its attempt unchanged) after the group changed.
    fn reprepare(&mut self, what: &str) -> Result<(), JourneyError> {
        let (slot, attempt) = {
            let g = self.unstarted(what)?;
            (g.slot, g.attempt)
        };
        let again = self.prepare(slot, attempt)?;
        if let Some(g) = self.record.games.last_mut() {
            *g = again;
        }
        Ok(())
    }

    /// Records the in-turn group the room formed; the pending round becomes the group's.
    fn grouped(
        &mut self,
        members: Vec<ParticipantId>,
        seats: Vec<usize>,
        at: Millis,
    ) -> Result<(), JourneyError> {
        let refuse = |reason: String| JourneyError::Record {
            participant: self.record.participant.to_string(),
            reason,
        };
        if let Some(g) = &self.record.group {
            if g.members == members && g.seats == seats {
                return Ok(()); // told twice
            }
            return Err(refuse("already has a group to train with".into()));
        }
        if !self.pairing().is_some_and(|p| p.in_turn()) {
            return Err(refuse(
                "the condition does not train in turn (pairing.training is not \"in-turn\")".into(),
            ));
        }
        let Some(index) = members.iter().position(|m| *m == self.record.participant) else {
            return Err(refuse("the group does not include this participant".into()));
        };
        if seats.len() != members.len() {
            return Err(refuse(format!(
                "{} seats for a group of {}",
                seats.len(),
                members.len()
            )));
        }
        self.unstarted("grouping")?;
        self.record.group = Some(GroupRecord {
            members,
            seats,
            index,
            formed_ms: at,
            left_ms: None,
            left_reason: None,
        });
        self.reprepare("grouping")
    }

    /// The group broke up: the participant trains alone from now on (their pending round too).
    fn partner_gone(&mut self, reason: String, at: Millis) -> Result<(), JourneyError> {
        let Some(g) = self.record.group.as_mut().filter(|g| g.active()) else {
            return Ok(());
        };
        g.left_ms = Some(at);
        g.left_reason = Some(reason);
        let pending = self
            .record
            .current_game()
            .is_some_and(|g| g.started_ms.is_none() && matches!(g.slot, Slot::Training { .. }));
        if pending {
            self.reprepare("a partner leaving")?;
        }
        Ok(())
    }

    /// The condition's pairing, if it has one.
    fn pairing(&self) -> Option<&crate::pairing::Pairing> {
        self.condition()?.pairing.as_ref()
    }

    /// The player indices people play in the current game as planned: the participant's own,
    /// or every `"human"` seat when the condition pairs people for it (empty with no game).
    pub fn people(&self) -> Vec<usize> {
        let Some(g) = self.record.current_game() else {
            return Vec::new();
        };
        let paired = match g.slot {
            Slot::Evaluation { .. } => self.pairing().filter(|p| p.group_size() >= 2),
            Slot::Training { .. } => self.training_group().and(self.pairing()),
            Slot::Tutorial => None,
        };
        paired.map_or_else(|| vec![g.human], |p| p.human_seats())
    }

    /// The group this participant trains with in turn now, if any (a group whose seats do not fit
    /// its members, as no journey records, counts as none).
    pub fn training_group(&self) -> Option<&GroupRecord> {
        let fits = |g: &&GroupRecord| g.index < g.members.len() && g.seats.len() == g.members.len();
        let g = self
            .record
            .group
            .as_ref()
            .filter(|g| g.active())
            .filter(fits)?;
        self.pairing().filter(|p| p.in_turn()).map(|_| g)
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
            });
        }
        self.record.stage_times.push(StageTime {
            stage: stage.clone(),
            at,
        });
        self.record.stage = stage;
        Ok(())
    }

    /// The pending record of attempt `attempt` at `slot`: who plays what, and the teacher's choice.
    fn prepare(&self, slot: Slot, attempt: u32) -> Result<GameRecord, JourneyError> {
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
                            Seat::Human => "whole task".to_string(),
                            Seat::Robot(_) => "partner".to_string(),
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
            started_ms: None,
            ended_ms: None,
            outcome: None,
        })
    }

    /// A retried round keeps the decision of its first attempt (the teacher saw nothing since).
    fn reuse_decision(&self, slot: Slot) -> Option<DecisionRecord> {
        self.record
            .games
            .iter()
            .rev()
            .find(|g| g.slot == slot)
            .and_then(|g| g.decision.clone())
    }

    /// The teacher's choice for 0-based teaching round `round`, from the record's observations.
    fn decide(&self, round: u32) -> Result<DecisionRecord, JourneyError> {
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
            bots::Rng::seed_from_u64(mix(self.record.seed ^ TEACHER_STREAM, u64::from(round)));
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

/// FNV-1a, 64 bit: a stable hash of an id (std's hasher is not stable across releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}
