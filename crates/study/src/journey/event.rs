//! What may happen to a participant's journey ([`JourneyEvent`]) and why the journey refuses an
//! event ([`JourneyError`]): the journey's vocabulary, kept apart from its rules.

use crate::participant::ParticipantId;
use crate::record::*;
use crate::survey::{Answer, AnswerError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Something the participant (or the game server) did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum JourneyEvent {
    /// Left the landing page for the consent form.
    Begin,
    /// Answered the consent form (agreeing needs a condition: see [`Journey::assign`](super::Journey::assign)).
    Consent {
        /// Whether they agreed.
        agreed: bool,
    },
    /// Finished reading the instructions.
    InstructionsDone,
    /// The server spawned the current game, writing to `log`.
    GameStarted {
        /// The current game's log name, as in its [`GameRequest`](crate::request::GameRequest).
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
    /// `GameStarted` twice for one attempt (use [`Journey::interrupted`](super::Journey::interrupted) after a restart).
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
