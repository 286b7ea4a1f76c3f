//! What the study shows, as serde types: the participant's page ([`ParticipantView`]) and the
//! admin's tables ([`Summary`], [`RecordError`], [`ConditionCount`], [`Seeds`]). Built from a
//! journey alone, so the server only adds what it knows about running games ([`Playing`]).
//!
//! Numbers that may be non-finite go through `sessionlog::num` (so `inf` reads `"inf"`, never
//! `null`); 64-bit seeds, which JavaScript cannot hold exactly, are strings.

use crate::config::StudyConfig;
use crate::journey::Journey;
use crate::participant::ParticipantId;
use crate::record::{GameOutcome, Millis, Stage, StudyRecord};
use crate::survey::SurveyItem;
use crate::tutorial::TutorialTask;
use serde::Serialize;

/// The participant page's view: stage, the current game, the survey, the completion. The
/// condition's name is not shown (participants are blind to it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParticipantView {
    /// The participant id.
    pub participant: ParticipantId,
    /// The stage kind's name (`training`, `survey`...).
    pub stage: &'static str,
    /// The stage with its game numbers.
    pub detail: Stage,
    /// Games finished and games in the schedule.
    pub progress: Progress,
    /// The current game, at a game stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub game: Option<GameView>,
    /// The questionnaire, at the survey stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub survey: Option<Vec<SurveyItem>>,
    /// The completion code and redirect, once complete.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub completion: Option<CompletionView>,
    /// The games finished so far.
    pub played: Vec<PlayedView>,
    /// The instructions as this participant's condition words them (at the instructions stage).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instructions: Option<String>,
}

impl ParticipantView {
    /// What anyone but the participant may learn from their id: that it has finished. The
    /// completion code, redirect and scores are left out (the page then says the id is done).
    pub fn finished_only(self) -> ParticipantView {
        ParticipantView {
            game: None,
            survey: None,
            completion: self.completion.map(|_| CompletionView {
                code: String::new(),
                redirect_url: String::new(),
                no_partner: false,
                attempts_ran_out: None,
                platform: None,
            }),
            played: Vec::new(),
            ..self
        }
    }
}

/// Games played (distinct slots with a counted attempt), games moved past without one, and games
/// in the whole schedule (first attempts).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Progress {
    /// Slots with a finished (counted) attempt.
    pub done: usize,
    /// Slots in the schedule.
    pub total: u32,
    /// Slots moved past without a counted attempt (see [`StudyRecord::skipped_games`]).
    pub skipped: usize,
    /// The kinds (`tutorial`, `training`, `evaluation`) with at least one such slot: the page
    /// marks those parts as skipped, not done.
    pub skipped_kinds: Vec<&'static str>,
}

/// The current game as the page shows it before and while it is played.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GameView {
    /// Heading, e.g. `Training game 2 of 5, round 1 of 2`.
    pub title: String,
    /// What to do this game.
    pub instruction: String,
    /// Role label per player index.
    pub roles: Vec<String>,
    /// The participant's player index.
    pub you: usize,
    /// The player indices people play, as planned; the others are robots.
    pub people: Vec<usize>,
    /// `tutorial`, `training`, `evaluation`.
    pub kind: &'static str,
    /// 1-based attempt.
    pub attempt: u32,
    /// Length in steps.
    pub steps: u32,
    /// The practice game's checklist, in order (empty for other games or without one).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tasks: Vec<TutorialTask>,
    /// The checklist tasks done in the last finished attempt (the server's check of its log).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tasks_done: Vec<TutorialTask>,
    /// From when (ms since the epoch, server clock) the practice game may be skipped, if ever.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skip_at_ms: Option<Millis>,
    /// Whether the server has a game running for it.
    pub running: bool,
}

/// The completion shown at the end.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct CompletionView {
    /// The code (may be empty).
    pub code: String,
    /// Where to go (may be empty).
    pub redirect_url: String,
    /// Whether the journey ended because nobody came to play with the participant (the waiting
    /// room's `end:<code>` fallback): the page says so above the code.
    pub no_partner: bool,
    /// The game whose attempts ran out when the study ends there (`when_attempts_run_out =
    /// "end:<code>"`), as its slot name; the page says so above the code.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attempts_ran_out: Option<String>,
    /// The recruiting platform the entry link came from (`Prolific`), so the page can say where
    /// to enter the code.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub platform: Option<&'static str>,
}

/// One finished game, for the page's list.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlayedView {
    /// The slot's name (`training-g1-r2`).
    pub slot: String,
    /// Soups delivered.
    pub soups: u32,
    /// Team score.
    #[serde(serialize_with = "sessionlog::num::scalar::serialize")]
    pub score: f64,
    /// The participant's own part and the others', in words, e.g. "You put 5 onions in pots and
    /// served 1 soup; the robot served 3 soups." (empty when the game's events were not counted).
    pub line: String,
}

/// "1 soup", "3 soups".
fn count(n: u32, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// What one player did, as a phrase ("put 5 onions in pots and served 1 soup"), or "did not put
/// an onion in a pot or serve a soup".
fn deeds(p: &crate::record::PlayerPart) -> String {
    let mut d = Vec::new();
    if p.onions_potted > 0 {
        d.push(format!(
            "put {} in pots",
            count(p.onions_potted, "onion", "onions")
        ));
    }
    if p.soups_dished > 0 && p.soups_served == 0 {
        d.push(format!(
            "dished up {}",
            count(p.soups_dished, "soup", "soups")
        ));
    }
    if p.soups_served > 0 {
        d.push(format!("served {}", count(p.soups_served, "soup", "soups")));
    }
    match d.as_slice() {
        [] => "did not put an onion in a pot or serve a soup".into(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// The line after a game about the participant's part (player `me`) and their partners'.
pub fn part_line(g: &crate::record::GameRecord, r: &crate::record::GameResult) -> String {
    let Some(mine) = r.parts.iter().find(|p| p.player == g.human) else {
        return String::new();
    };
    let others: Vec<String> =
        r.parts
            .iter()
            .filter(|p| p.player != g.human)
            .map(|p| {
                let person = g.partners.iter().any(|x| {
                    x.player == p.player && x.kind == crate::record::PartnerKind::Participant
                });
                let who = match (person, r.parts.len() > 2) {
                    (true, false) => "your partner".to_string(),
                    (false, false) => "the robot".to_string(),
                    (true, true) => format!("your partner P{}", p.player + 1),
                    (false, true) => format!("robot P{}", p.player + 1),
                };
                format!("{who} {}", deeds(p))
            })
            .collect();
    let mut line = format!("You {}", deeds(mine));
    if !others.is_empty() {
        line.push_str("; ");
        line.push_str(&others.join("; "));
    }
    line.push('.');
    line
}

impl ParticipantView {
    /// The view of `journey`; `running` says whether its current game is being played now.
    pub fn of(journey: &Journey, running: bool) -> ParticipantView {
        let r = journey.record();
        let stage = journey.stage();
        let game = journey.game_request().map(|req| GameView {
            title: req.title,
            instruction: req.instruction,
            roles: req.roles,
            you: req.human,
            people: journey.people(),
            kind: req.slot.kind(),
            attempt: req.attempt,
            steps: req.horizon,
            tasks_done: if req.tasks.is_empty() {
                Vec::new()
            } else {
                last_tasks_done(r)
            },
            tasks: req.tasks,
            skip_at_ms: journey.tutorial_skip_at(),
            running,
        });
        let played = r
            .games
            .iter()
            .filter_map(|g| match &g.outcome {
                Some(GameOutcome::Finished(res)) => Some(PlayedView {
                    slot: g.slot.name(),
                    soups: res.soups,
                    score: res.sparse_total,
                    line: part_line(g, res),
                }),
                _ => None,
            })
            .collect();
        ParticipantView {
            participant: r.participant.clone(),
            stage: stage.name(),
            detail: stage.clone(),
            progress: progress(journey.config(), r),
            game,
            survey: (*stage == Stage::Survey).then(|| journey.config().survey.clone()),
            completion: journey.completion().map(|c| CompletionView {
                code: c.code.clone(),
                redirect_url: c.redirect_url.clone(),
                no_partner: c.fallback.is_some(),
                attempts_ran_out: c.attempts_ran_out.clone(),
                platform: r.prolific.as_ref().map(|_| "Prolific"),
            }),
            played,
            instructions: journey
                .condition()
                .filter(|_| *stage == Stage::Instructions)
                .map(|c| crate::texts::instructions_for(journey.config(), c)),
        }
    }
}

/// The checklist tasks of the last finished practice game.
fn last_tasks_done(r: &StudyRecord) -> Vec<TutorialTask> {
    r.games
        .iter()
        .rev()
        .find_map(|g| match (&g.slot, &g.outcome) {
            (crate::record::Slot::Tutorial, Some(GameOutcome::Finished(res))) => {
                Some(res.tasks_done.clone())
            }
            _ => None,
        })
        .unwrap_or_default()
}

fn progress(config: &StudyConfig, r: &StudyRecord) -> Progress {
    let total =
        u32::from(config.tutorial.enabled) + config.training_rounds() + config.evaluation.games;
    let finished: std::collections::HashSet<_> = r
        .games
        .iter()
        .filter(|g| matches!(g.outcome, Some(GameOutcome::Finished(_))))
        .map(|g| g.slot)
        .collect();
    let current = r.current_game().map(|g| g.slot);
    let mut skipped_slots: Vec<crate::record::Slot> = Vec::new();
    for g in &r.games {
        if !finished.contains(&g.slot)
            && Some(g.slot) != current
            && g.outcome.is_some()
            && !skipped_slots.contains(&g.slot)
        {
            skipped_slots.push(g.slot);
        }
    }
    let mut skipped_kinds: Vec<&'static str> = skipped_slots.iter().map(|s| s.kind()).collect();
    skipped_kinds.dedup();
    Progress {
        done: finished.len(),
        total,
        skipped: skipped_slots.len(),
        skipped_kinds,
    }
}

/// One participant in the admin's overview.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The participant id.
    pub participant: ParticipantId,
    /// The stage kind's name.
    pub stage: &'static str,
    /// The stage with its game numbers.
    pub detail: Stage,
    /// The condition, once assigned.
    pub condition: Option<String>,
    /// Game attempts with an outcome.
    pub games_done: usize,
    /// Games whose every attempt ended without counting (see [`StudyRecord::skipped_games`]).
    pub skipped_games: usize,
    /// When the record was created.
    pub created_ms: Millis,
    /// When the last stage was entered.
    pub last_ms: Option<Millis>,
    /// The running game, filled in by the server.
    pub playing: Option<Playing>,
    /// Whether the device check refused a browser with this id (`device-refusals.jsonl`): a
    /// recruit on a phone, never purged.
    pub device_refused: bool,
}

impl Summary {
    /// The summary of `journey` (no running game).
    pub fn of(journey: &Journey) -> Summary {
        let r = journey.record();
        Summary {
            participant: r.participant.clone(),
            stage: journey.stage().name(),
            detail: journey.stage().clone(),
            condition: r.condition.as_ref().map(|a| a.condition.clone()),
            games_done: r.games.iter().filter(|g| g.outcome.is_some()).count(),
            skipped_games: r.skipped_games(),
            created_ms: r.created_ms,
            last_ms: r.stage_times.last().map(|s| s.at),
            playing: None,
            device_refused: false,
        }
    }
}

/// A running game, as the admin sees it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Playing {
    /// The game's log name in the participant's directory.
    pub log: String,
    /// The server's game id.
    pub game_id: String,
    /// Where the game is.
    pub status: GameStatus,
}

/// Where a game is in its life (the server's game status, as JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "state", rename_all = "kebab-case")]
pub enum GameStatus {
    /// Waiting for the player's `start`.
    Waiting,
    /// Ticking.
    Running {
        /// Steps taken.
        step: u32,
    },
    /// Paused: the player's connection dropped.
    Paused {
        /// Steps taken.
        step: u32,
    },
    /// Over.
    Ended {
        /// Why it ended.
        reason: sessionlog::EndReason,
        /// Steps played.
        steps: u32,
        /// Team score.
        #[serde(serialize_with = "sessionlog::num::scalar::serialize")]
        score: f64,
    },
}

/// A participant whose record could not be loaded: listed, never fatal to the others.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct RecordError {
    /// The participant id (the directory's name).
    pub participant: String,
    /// The file, relative to the data directory.
    pub file: String,
    /// Why, without the server's path.
    pub reason: String,
}

/// One condition and how many participants it has.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ConditionCount {
    /// Condition name.
    pub name: String,
    /// Its teacher strategy.
    pub teacher: String,
    /// Participants assigned so far.
    pub count: u32,
    /// `study.target_per_condition`, the bar's full length (`None`: no target).
    pub target: Option<u32>,
}

/// A record's 64-bit seeds as decimal strings (JavaScript numbers lose digits above 2^53).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Seeds {
    /// The participant's seed.
    pub participant: String,
    /// Each game attempt's robot seed, in record order.
    pub games: Vec<String>,
}

impl Seeds {
    /// The seeds of `record`.
    pub fn of(record: &StudyRecord) -> Seeds {
        Seeds {
            participant: record.seed.to_string(),
            games: record.games.iter().map(|g| g.seed.to_string()).collect(),
        }
    }
}
