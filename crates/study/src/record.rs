//! The study record: everything one participant did, as one JSON document (`study.json` in the
//! participant's directory). It is the journey's whole state, so a record read back after a restart
//! resumes the participant exactly where they were.
//!
//! Times are wall-clock milliseconds since the Unix epoch, supplied by the caller ([`Millis`]): the
//! journey never reads a clock, which keeps it a pure, testable state machine.

use crate::participant::{ParticipantId, ProlificIds};
use crate::survey::Answer;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Wall-clock time in milliseconds since the Unix epoch, given by the caller.
pub type Millis = u64;

/// The value of a record's `format` field.
pub const RECORD_FORMAT: &str = "coach-study-record";

/// The record schema version this crate writes and reads.
pub const RECORD_VERSION: u32 = 1;

/// Where a participant is. Game numbers are 1-based, as the participant sees them.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "stage", rename_all = "kebab-case")]
pub enum Stage {
    /// The study's first page.
    Landing,
    /// The consent form.
    Consent,
    /// How to play.
    Instructions,
    /// The practice game.
    Tutorial,
    /// Teaching round `round` of training game `game`.
    Training {
        /// Training game, 1-based.
        game: u32,
        /// Round within the game, 1-based.
        round: u32,
    },
    /// Evaluation game `game` with the unseen partner.
    Evaluation {
        /// Evaluation game, 1-based.
        game: u32,
    },
    /// The questionnaire.
    Survey,
    /// Done: the completion code or redirect is shown.
    Complete,
    /// Consent declined: the study ended politely.
    Declined,
}

impl Stage {
    /// The stage kind's name (`training`, `survey`...).
    pub fn name(&self) -> &'static str {
        match self {
            Stage::Landing => "landing",
            Stage::Consent => "consent",
            Stage::Instructions => "instructions",
            Stage::Tutorial => "tutorial",
            Stage::Training { .. } => "training",
            Stage::Evaluation { .. } => "evaluation",
            Stage::Survey => "survey",
            Stage::Complete => "complete",
            Stage::Declined => "declined",
        }
    }

    /// The game this stage plays, if it is a game stage.
    pub fn slot(&self) -> Option<Slot> {
        match *self {
            Stage::Tutorial => Some(Slot::Tutorial),
            Stage::Training { game, round } => Some(Slot::Training { game, round }),
            Stage::Evaluation { game } => Some(Slot::Evaluation { game }),
            _ => None,
        }
    }

    /// Whether nothing more can happen (complete or declined).
    pub fn is_final(&self) -> bool {
        matches!(self, Stage::Complete | Stage::Declined)
    }
}

/// One game of the study's schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Slot {
    /// The practice game.
    Tutorial,
    /// A teaching round.
    Training {
        /// Training game, 1-based.
        game: u32,
        /// Round within it, 1-based.
        round: u32,
    },
    /// A game with the unseen partner.
    Evaluation {
        /// Evaluation game, 1-based.
        game: u32,
    },
}

impl Slot {
    /// A file-name-safe name: `tutorial`, `training-g2-r1`, `evaluation-g1`.
    pub fn name(&self) -> String {
        match self {
            Slot::Tutorial => "tutorial".into(),
            Slot::Training { game, round } => format!("training-g{game}-r{round}"),
            Slot::Evaluation { game } => format!("evaluation-g{game}"),
        }
    }

    /// The kind's name (`tutorial`, `training`, `evaluation`).
    pub fn kind(&self) -> &'static str {
        match self {
            Slot::Tutorial => "tutorial",
            Slot::Training { .. } => "training",
            Slot::Evaluation { .. } => "evaluation",
        }
    }

    /// The stage that plays this slot.
    pub fn stage(&self) -> Stage {
        match *self {
            Slot::Tutorial => Stage::Tutorial,
            Slot::Training { game, round } => Stage::Training { game, round },
            Slot::Evaluation { game } => Stage::Evaluation { game },
        }
    }
}

/// When a stage was entered.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StageTime {
    /// The stage.
    #[serde(flatten)]
    pub stage: Stage,
    /// When it was entered.
    pub at: Millis,
}

/// The consent answer.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Consent {
    /// Whether the participant agreed.
    pub agreed: bool,
    /// When.
    pub at: Millis,
}

/// A participant's condition, and why it was chosen.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Assignment {
    /// The participant.
    pub participant: ParticipantId,
    /// Condition name.
    pub condition: String,
    /// Its index in the study file's `conditions`.
    pub index: usize,
    /// Why, e.g. `least filled: counts [3,3,2]`.
    pub reason: String,
    /// Participants per condition before this one.
    pub counts: Vec<u32>,
    /// 0-based position in the study's assignment log.
    pub sequence: u64,
    /// When.
    pub at: Millis,
}

/// What the teacher decided for a training round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecisionRecord {
    /// 0-based teaching round over the whole training (game-major).
    pub teacher_round: u32,
    /// The skill index chosen (0 = ingredients, 1 = delivery).
    pub skill: usize,
    /// That skill's role name (the participant's role in a practice round; nominal otherwise).
    pub role: String,
    /// What the robot does: `practice`, `fully-assistive`, `random-actions`.
    pub plan: String,
    /// `initial`, `adaptive` or `fixed`.
    pub phase: String,
    /// The teacher's mastery estimates E\[P_k\] before the round, by skill index.
    pub p: Vec<f64>,
    /// Observations the teacher had when it decided.
    pub observed: u32,
}

/// How a game ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum GameOutcome {
    /// Played to its horizon.
    Finished(GameResult),
    /// Cut short (disconnect timeout, shutdown, server restart); offered again up to `max_attempts`.
    Aborted {
        /// Why (the log's end reason or `interrupted`).
        reason: String,
    },
}

/// How an aborted game's reason starts when the participant never started their own game (0 steps
/// played: the ticket was never opened, or they left before `start`). It uses an attempt like a
/// game cut short, so asking for games and never playing them cannot go on without end; once
/// `max_attempts` are used the game is skipped and the participant flagged (the export's
/// `skipped_games`).
pub const NOT_STARTED: &str = "not_started: ";

/// How an aborted game's reason starts when a game of several people never started: someone else
/// may not have come, so it is offered again without using up an attempt.
pub const NOT_STARTED_SHARED: &str = "not_started_shared: ";

/// How the aborted reason of a game starts when nobody came to play it with the participant and
/// the condition's fallback ended their journey (`end:<code>`).
pub const NO_PARTNER: &str = "no_partner: ";

/// How an aborted training round's reason starts when the participant's partner left it for good:
/// not the participant's doing, so it is offered again (alone) without using up an attempt.
pub const PARTNER_GONE: &str = "partner_gone: ";

impl GameOutcome {
    /// Whether this is an abort of a game that was never started (see [`NOT_STARTED`] and
    /// [`NOT_STARTED_SHARED`]).
    pub fn never_started(&self) -> bool {
        matches!(self, GameOutcome::Aborted { reason }
            if reason.starts_with(NOT_STARTED) || reason.starts_with(NOT_STARTED_SHARED))
    }

    /// Whether this abort does not use up an attempt: a game of several people that never
    /// started ([`NOT_STARTED_SHARED`]), or a round the participant's partner left
    /// ([`PARTNER_GONE`]). A participant's own game never started does use one ([`NOT_STARTED`]).
    pub fn free_retry(&self) -> bool {
        matches!(self, GameOutcome::Aborted { reason }
            if reason.starts_with(NOT_STARTED_SHARED) || reason.starts_with(PARTNER_GONE))
    }
}

/// The figures of a finished game (see [`crate::observe::game_outcome`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GameResult {
    /// Steps played.
    pub steps: u32,
    /// Soups the team delivered.
    pub soups: u32,
    /// Team sparse reward (the score).
    pub sparse_total: f64,
    /// The participant's output in the round's role (training only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human_output: Option<u32>,
    /// The role expert's mean output beside the same robot (training only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expert_output: Option<f64>,
    /// The teacher's observation v ∈ [0, 1] (required for training rounds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<f64>,
    /// The practice game's checklist tasks the participant did, in order (tutorial only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tasks_done: Vec<crate::tutorial::TutorialTask>,
    /// What each player did, counted from the log's kitchen events (for the participant's
    /// line after the game about their own part).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<PlayerPart>,
}

/// One player's part in a game, from the log's kitchen events.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlayerPart {
    /// The player index.
    pub player: usize,
    /// Onions they put in pots (`potting_onion`).
    pub onions_potted: u32,
    /// Soups they put on a dish (`soup_pickup`).
    pub soups_dished: u32,
    /// Soups they served (`soup_delivery`).
    pub soups_served: u32,
}

impl PlayerPart {
    /// Every player's part in `log`.
    pub fn of_log(log: &sessionlog::Log) -> Vec<PlayerPart> {
        let n = log.header.agents.len();
        let mut parts: Vec<PlayerPart> = (0..n)
            .map(|player| PlayerPart {
                player,
                ..PlayerPart::default()
            })
            .collect();
        for s in &log.steps {
            for (i, events) in s.events_by_agent.iter().enumerate().take(n) {
                for e in events.iter() {
                    match e {
                        kitchen::Event::PottingOnion => parts[i].onions_potted += 1,
                        kitchen::Event::SoupPickup => parts[i].soups_dished += 1,
                        kitchen::Event::SoupDelivery => parts[i].soups_served += 1,
                        _ => {}
                    }
                }
            }
        }
        parts
    }
}

impl GameResult {
    /// The team's totals from a log's end record (no teaching figures).
    pub fn of_end(end: &sessionlog::EndRecord) -> GameResult {
        GameResult {
            steps: end.steps,
            soups: end.soups,
            sparse_total: end.sparse_total,
            human_output: None,
            expert_output: None,
            v: None,
            tasks_done: Vec::new(),
            parts: Vec::new(),
        }
    }
}

/// One attempt at one game of the schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GameRecord {
    /// Which game.
    pub slot: Slot,
    /// 1-based attempt at this slot.
    pub attempt: u32,
    /// Session-log file name inside the participant's directory.
    pub log: String,
    /// Layout name or path.
    pub layout: String,
    /// Length in steps.
    pub horizon: u32,
    /// The participant's player index.
    pub human: usize,
    /// The robot's `bots` name.
    pub robot: String,
    /// Role label per player index, as shown on screen.
    pub roles: Vec<String>,
    /// Seed of the robot's random choices.
    pub seed: u64,
    /// The teacher's decision (training rounds; none in a partner round).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decision: Option<DecisionRecord>,
    /// In a training round played in turn (`pairing.training = "in-turn"`): the member the teacher
    /// teaches this round. This participant when it is theirs; another member in a partner round,
    /// where this participant plays the complementary role and is not observed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub student: Option<ParticipantId>,
    /// Who played the other seats, from the game's log header when it was spawned (empty before
    /// that): a participant (by id) or a robot (by name), per player index.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub partners: Vec<Partner>,
    /// When the game was announced as started.
    #[serde(default)]
    pub started_ms: Option<Millis>,
    /// When it ended.
    #[serde(default)]
    pub ended_ms: Option<Millis>,
    /// How it ended; `None` while pending or running.
    #[serde(default)]
    pub outcome: Option<GameOutcome>,
}

/// Who played one of the other seats of a game.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Partner {
    /// The player index.
    pub player: usize,
    /// `participant` or `robot`.
    pub kind: PartnerKind,
    /// The participant's id, or the robot's `bots` name.
    pub name: String,
}

/// What kind of player a partner is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PartnerKind {
    /// Another participant of the study.
    Participant,
    /// A robot.
    Robot,
}

impl PartnerKind {
    /// `participant` or `robot`.
    pub fn name(self) -> &'static str {
        match self {
            PartnerKind::Participant => "participant",
            PartnerKind::Robot => "robot",
        }
    }
}

/// The partners of player `me` in a game with log header `h`: every other seat, a participant
/// when the header's `agents` says `human` (named by `meta.participants`), else that robot.
pub fn partners_in(h: &sessionlog::Header, me: usize) -> Vec<Partner> {
    h.agents
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != me)
        .map(|(i, a)| {
            if a == "human" {
                Partner {
                    player: i,
                    kind: PartnerKind::Participant,
                    name: h.participant_at(i).unwrap_or_default().to_string(),
                }
            } else {
                Partner {
                    player: i,
                    kind: PartnerKind::Robot,
                    name: a.clone(),
                }
            }
        })
        .collect()
}

/// The survey answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveyResponse {
    /// Answer by item id.
    pub answers: BTreeMap<String, Answer>,
    /// When they were submitted.
    pub at: Millis,
}

/// What the participant was given at the end.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Completion {
    /// The completion code (may be empty).
    pub code: String,
    /// Where they were sent (may be empty).
    pub redirect_url: String,
    /// When.
    pub at: Millis,
    /// The waiting room's fallback that ended the journey here (`end:<code>`), when it did: the
    /// code is the fallback's, not the study's, and the evaluation was not played.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
    /// The game whose attempts ran out when the study's `when_attempts_run_out` is `end:<code>`
    /// (its slot name): the journey ended there with that code.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attempts_ran_out: Option<String>,
}

/// The whole record of one participant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyRecord {
    /// Always [`RECORD_FORMAT`].
    pub format: String,
    /// [`RECORD_VERSION`].
    pub version: u32,
    /// The study's name (`study.name`).
    pub study: String,
    /// The participant.
    pub participant: ParticipantId,
    /// Prolific's ids, when they came from Prolific.
    pub prolific: Option<ProlificIds>,
    /// The participant's seed (teacher draws, robot games), derived from the study seed and the id.
    pub seed: u64,
    /// When the record was created.
    pub created_ms: Millis,
    /// Where the participant is now.
    pub stage: Stage,
    /// Every stage entered, in order.
    pub stage_times: Vec<StageTime>,
    /// The consent answer.
    pub consent: Option<Consent>,
    /// The condition (assigned on consent).
    pub condition: Option<Assignment>,
    /// Every game attempt, in order; the last one without an outcome is the current game.
    pub games: Vec<GameRecord>,
    /// The survey answers.
    pub survey: Option<SurveyResponse>,
    /// The completion shown.
    pub completion: Option<Completion>,
    /// The group the participant trains with in turn (`pairing.training = "in-turn"`), once it formed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<GroupRecord>,
}

/// A group that trains together in turn: formed once, in the waiting room at the first training
/// round, and kept for the later rounds and the evaluation.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroupRecord {
    /// The members in seat order (arrival order), this participant among them.
    pub members: Vec<ParticipantId>,
    /// The player index each member plays, in member order.
    pub seats: Vec<usize>,
    /// This participant's place in `members`.
    pub index: usize,
    /// When the group formed.
    pub formed_ms: Millis,
    /// When a member left for good; from then on this participant trains alone with the robot
    /// teacher (and waits for a new partner before a game played with people).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left_ms: Option<Millis>,
    /// Why the group broke up (the game's end reason).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left_reason: Option<String>,
}

impl GroupRecord {
    /// Whether the group still plays together.
    pub fn active(&self) -> bool {
        self.left_ms.is_none()
    }
}

impl StudyRecord {
    /// The game being played or about to be: the last attempt, if it has no outcome yet.
    pub fn current_game(&self) -> Option<&GameRecord> {
        self.games.last().filter(|g| g.outcome.is_none())
    }

    /// Games of the schedule the participant moved past without one counted attempt: every
    /// attempt ended aborted (cut short, never started, or too little play).
    pub fn skipped_games(&self) -> usize {
        let mut slots: Vec<Slot> = Vec::new();
        for g in &self.games {
            if !slots.contains(&g.slot) {
                slots.push(g.slot);
            }
        }
        slots
            .iter()
            .filter(|slot| {
                let mut tries = self.games.iter().filter(|g| g.slot == **slot).peekable();
                tries.peek().is_some()
                    && tries.all(|g| matches!(g.outcome, Some(GameOutcome::Aborted { .. })))
                    && self.current_game().is_none_or(|c| c.slot != **slot)
            })
            .count()
    }
}
