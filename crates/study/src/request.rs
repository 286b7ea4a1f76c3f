//! [`GameRequest`]: what the server must spawn for the current stage, as plain data. The server turns
//! it into its own `GameSpec` (compiling the layout, building the robot) and writes the session log
//! to `<participant dir>/<log>`; everything the analysis needs to know about the game is in `meta`,
//! which goes into the log header.

use crate::config::StudyConfig;
use crate::record::{GameRecord, Slot, StudyRecord};
use serde::{Deserialize, Serialize};

/// One game to spawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GameRequest {
    /// Which game of the schedule.
    pub slot: Slot,
    /// 1-based attempt at it.
    pub attempt: u32,
    /// Session-log file name, relative to the participant's directory.
    pub log: String,
    /// Layout name or path (`layouts::find`).
    pub layout: String,
    /// Game length in steps.
    pub horizon: u32,
    /// Tick period in milliseconds.
    pub tick_ms: u64,
    /// The participant's player index.
    pub human: usize,
    /// The robot's `bots` name (the other player index).
    pub robot: String,
    /// Role label per player index, for the screen (`roles` in the `welcome` message).
    pub roles: Vec<String>,
    /// The role whose output is observed (training rounds), by name.
    pub observed_role: Option<String>,
    /// Seed of the robot's random choices.
    pub seed: u64,
    /// Heading for the screen, e.g. `Training game 2 of 5, round 1 of 2`.
    pub title: String,
    /// One sentence telling the participant what to do this game.
    pub instruction: String,
    /// Facts for the log header's `meta` (study, participant, condition, slot, role, plan...).
    pub meta: serde_json::Map<String, serde_json::Value>,
    /// The checklist the practice game checks (`tutorial.tasks`; empty for other games).
    #[serde(default)]
    pub tasks: Vec<crate::tutorial::TutorialTask>,
    /// In a training round played in turn: the member the teacher teaches (see
    /// [`GameRecord::student`]).
    #[serde(default)]
    pub student: Option<crate::participant::ParticipantId>,
}

impl GameRequest {
    /// The robots in player-index order (the server's `GameSpec::robots`).
    pub fn robots(&self) -> Vec<String> {
        vec![self.robot.clone()]
    }

    /// The request for a pending game record.
    pub(crate) fn from_record(
        config: &StudyConfig,
        record: &StudyRecord,
        g: &GameRecord,
    ) -> GameRequest {
        let t = &config.training;
        let plan = g.decision.as_ref().map(|d| d.plan.as_str());
        let you = g.roles.get(g.human).cloned().unwrap_or_default();
        let (title, instruction) = match g.slot {
            Slot::Tutorial if !config.tutorial.tasks.is_empty() => (
                "Practice game".to_string(),
                "Learn the controls: do each step of the checklist in order; this game does not count."
                    .to_string(),
            ),
            Slot::Tutorial => (
                "Practice game".to_string(),
                "Learn the controls: cook onion soups and serve them; this game does not count."
                    .to_string(),
            ),
            Slot::Training { game, round } => {
                let title = format!(
                    "Training game {game} of {}, round {round} of {}",
                    t.games, t.rounds_per_game
                );
                // In turn (`g.student`), the other role is played by a person, not the robot.
                let (other, learning) = match (&g.student, plan) {
                    (Some(_), None) => ("Your partner", "Your partner is the one learning this round. "),
                    (Some(_), Some(_)) => ("Your partner", ""),
                    (None, _) => ("The robot", ""),
                };
                let what = match plan {
                    Some("fully-assistive") => "The robot can do the whole task this round; play as you like.".to_string(),
                    Some("random-actions") => "Do the whole task: the robot moves at random this round.".to_string(),
                    _ if you == "ingredients" => format!(
                        "{learning}Your job: bring ingredients to the pots and start them cooking. {other} serves."
                    ),
                    _ if you == "delivery" => format!(
                        "{learning}Your job: take cooked soup to the serving counter with a dish. {other} fills the pots."
                    ),
                    _ => format!("{learning}Your job is shown when the game starts."),
                };
                (title, what)
            }
            Slot::Evaluation { game } => (
                format!("Final game {game} of {}", config.evaluation.games),
                "A new partner: do whatever helps the team serve the most soups.".to_string(),
            ),
        };
        let mut meta = serde_json::Map::new();
        let mut put = |k: &str, v: serde_json::Value| {
            meta.insert(k.to_string(), v);
        };
        put("study", record.study.clone().into());
        put("participant", record.participant.to_string().into());
        if let Some(a) = &record.condition {
            put("condition", a.condition.clone().into());
        }
        put("slot", g.slot.name().into());
        put("kind", g.slot.kind().into());
        match g.slot {
            Slot::Training { game, round } => {
                put("game", game.into());
                put("round", round.into());
            }
            Slot::Evaluation { game } => put("game", game.into()),
            Slot::Tutorial => {}
        }
        put("attempt", g.attempt.into());
        if let Some(student) = &g.student {
            put("student", student.to_string().into());
        }
        put("roles", serde_json::json!(g.roles));
        if let Some(d) = &g.decision {
            put("teacher_round", d.teacher_round.into());
            put("role", d.role.clone().into());
            put("plan", d.plan.clone().into());
            put("phase", d.phase.clone().into());
            put("p", serde_json::json!(d.p));
        }
        GameRequest {
            slot: g.slot,
            attempt: g.attempt,
            log: g.log.clone(),
            layout: g.layout.clone(),
            horizon: g.horizon,
            tick_ms: config.study.tick_ms,
            human: g.human,
            robot: g.robot.clone(),
            roles: g.roles.clone(),
            observed_role: g.decision.as_ref().map(|d| d.role.clone()),
            seed: g.seed,
            title,
            instruction,
            meta,
            tasks: if g.slot == Slot::Tutorial {
                config.tutorial.tasks.clone()
            } else {
                Vec::new()
            },
            student: g.student.clone(),
        }
    }
}

/// SplitMix64 of `a` and `b`: derives independent seeds from a base seed and a stream number.
pub(crate) fn mix(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
