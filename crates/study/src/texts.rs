//! What the participant's pages say: the `[texts]` section of the study file (consent, instructions,
//! debrief, the device-check page, the researchers' details and every role label), with defaults
//! good enough for a pilot, and the study's expected duration computed from its games and tick.
//!
//! The wording belongs to the study, not to the web client: an ethics board approves one consent
//! text for one study, so it lives (or is named) in the study file and is versioned with it. Long
//! texts are Markdown, inline or in a file the study file names (`consent = { file = "consent.md" }`,
//! resolved next to the study file by [`TextsSection::load_files`], through a reader the shell
//! passes: nothing here touches the file system). The pages render a small, safe subset of Markdown (web/study/markdown.js).

use crate::config::StudyConfig;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A Markdown text: inline in the study file, or the name of a file next to it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Text {
    /// The Markdown itself.
    Inline(String),
    /// `{ file = "consent.md" }`: a Markdown file, relative to the study file's directory.
    File(TextFile),
}

/// A text's file: `{ file = "consent.md" }` (no other key).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextFile {
    /// The file's path.
    pub file: PathBuf,
}

impl Text {
    fn inline(s: &str) -> Text {
        Text::Inline(s.to_string())
    }

    /// The Markdown, or "" for a file not yet loaded (servers load files at startup).
    pub fn markdown(&self) -> &str {
        match self {
            Text::Inline(s) => s,
            Text::File(_) => "",
        }
    }
}

/// `[texts]`: everything the participant reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TextsSection {
    /// The study's title on every page.
    pub title: String,
    /// The landing page (Markdown; `{minutes}`, `{min_width}`, `{min_height}` are filled in).
    pub landing: Text,
    /// The consent form (Markdown), shown above the researchers' details and the agree buttons.
    pub consent: Text,
    /// The instructions (Markdown), shown beside the pictures of the kitchen.
    pub instructions: Text,
    /// The debrief on the completion page (Markdown).
    pub debrief: Text,
    /// The page a participant on a phone or a small window gets instead of the study (Markdown).
    pub device: Text,
    /// Who runs the study (shown in the consent form), e.g. "Dr A. Researcher, Univ. of X".
    pub researcher: String,
    /// How to reach them (e-mail address or web page).
    pub contact: String,
    /// The ethics approval (board and reference number).
    pub ethics: String,
    /// How long the data are kept, and who may see them.
    pub retention: String,
    /// The payment, as promised on the recruiting platform.
    pub payment: String,
    /// The participant-facing name of each role id the games use (`ingredients`, `delivery`,
    /// `whole task`, `partner`, `free`, `random`); the defaults cover all of them.
    pub roles: BTreeMap<String, String>,
    /// The practice game's checklist, by task id (`pick-up-onion`, `put-onion-in-pot`,
    /// `pick-up-dish`, `pick-up-soup`, `serve-soup`); the defaults cover all of them.
    pub tasks: BTreeMap<String, String>,
    /// `[texts.device_check]`: what the device check before consent requires.
    pub device_check: DeviceCheck,
}

/// What the participant's computer must have; checked by the landing page before consent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeviceCheck {
    /// Whether the check runs at all.
    pub enabled: bool,
    /// Smallest browser window width in CSS pixels.
    pub min_width: u32,
    /// Smallest browser window height in CSS pixels.
    pub min_height: u32,
}

impl Default for DeviceCheck {
    fn default() -> Self {
        DeviceCheck {
            enabled: true,
            min_width: 900,
            min_height: 600,
        }
    }
}

/// A condition's own wording (`[conditions.texts]`): what fills the `{training}` and
/// `{final_partner}` placeholders of the landing page, consent and instructions for its
/// participants. Left out, each follows from the condition's teacher and pairing.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConditionTexts {
    /// What the training games are (Markdown, one sentence or a few), after "In the training games".
    pub training: Option<String>,
    /// Who the final game is with, e.g. "a new robot partner".
    pub final_partner: Option<String>,
}

/// The note under a consent whose researcher, contact or ethics details are missing (gone once
/// all three are set).
pub const PILOT_NOTE: &str = "*This is a pilot text: the researchers running this study have not \
filled in their {missing} in the study file yet (`[texts]` in the study file, docs/study-config.md).*";

/// The default `{training}` of each kind of condition.
fn default_training(c: &crate::config::Condition) -> String {
    use teaching::RobotPlan;
    let in_turn = c
        .pairing
        .as_ref()
        .is_some_and(|p| p.training == crate::pairing::Training::InTurn);
    match c.teacher.0.plan() {
        RobotPlan::Practice if in_turn => "you train together with another participant, and the \
            robot teacher gives one of you a job each round, either *bringing onions to the pots* \
            or *serving the soups*, and the other the other job. The game page always says what \
            your job is."
            .into(),
        RobotPlan::Practice => {
            "the robot is your teacher. Each round it gives you one job, either \
            *bringing onions to the pots* or *serving the soups*, and does the other job itself. \
            The game page always says what your job is."
                .into()
        }
        RobotPlan::FullyAssistive => "the robot can do the whole task by itself (cooking and \
            serving): play however you like beside it, and watch how it works. There is no job to \
            do in these games."
            .into(),
        RobotPlan::RandomActions => "the robot moves at random: cook and serve the soups yourself \
            as well as you can."
            .into(),
    }
}

/// The default `{final_partner}` of a condition: a person when its final game seats people.
fn default_final_partner(c: &crate::config::Condition) -> String {
    let people = c.pairing.as_ref().map_or(1, |p| p.group_size());
    if people < 2 {
        return "a new robot partner".into();
    }
    match c.pairing.as_ref().map(|p| &p.fallback) {
        Some(crate::pairing::Fallback::Robot(_)) => {
            "another participant of the study (or a robot, if nobody comes in time)".into()
        }
        _ => "another participant of the study".into(),
    }
}

/// The `{training}` and `{final_partner}` of condition `c`: its own texts, else the defaults.
pub fn condition_placeholders(c: &crate::config::Condition) -> (String, String) {
    (
        c.texts
            .training
            .clone()
            .unwrap_or_else(|| default_training(c)),
        c.texts
            .final_partner
            .clone()
            .unwrap_or_else(|| default_final_partner(c)),
    )
}

/// The placeholders before a condition is known (landing, consent): the conditions' own when
/// they all agree, else wording true of each.
fn neutral_placeholders(config: &StudyConfig) -> (String, String) {
    let all: Vec<(String, String)> = config
        .conditions
        .iter()
        .map(condition_placeholders)
        .collect();
    let same = |f: fn(&(String, String)) -> &String| all.windows(2).all(|w| f(&w[0]) == f(&w[1]));
    let training = match all.first() {
        Some(first) if same(|p| &p.0) => first.0.clone(),
        _ => "a robot plays with you; the game page always says what your job is, and what the \
              robot does."
            .into(),
    };
    let final_partner = match all.first() {
        Some(first) if same(|p| &p.1) => first.1.clone(),
        _ => "a new partner (a robot, or another participant of the study)".into(),
    };
    (training, final_partner)
}

/// The default participant-facing role names, by role id.
pub const DEFAULT_ROLES: [(&str, &str); 6] = [
    (
        "ingredients",
        "bring onions to the pots and start them cooking",
    ),
    ("delivery", "serve the cooked soups with a dish"),
    ("whole task", "cook and serve soups (everything)"),
    ("partner", "helps you cook and serve"),
    ("free", "anything you like: the robot can do everything"),
    ("random", "moves at random"),
];

impl Default for TextsSection {
    fn default() -> Self {
        TextsSection {
            title: "A cooking study".into(),
            landing: Text::inline(include_str!("../texts/landing.md")),
            consent: Text::inline(include_str!("../texts/consent.md")),
            instructions: Text::inline(include_str!("../texts/instructions.md")),
            debrief: Text::inline(include_str!("../texts/debrief.md")),
            device: Text::inline(include_str!("../texts/device.md")),
            researcher: String::new(),
            contact: String::new(),
            ethics: String::new(),
            retention: String::new(),
            payment: String::new(),
            roles: BTreeMap::new(),
            tasks: BTreeMap::new(),
            device_check: DeviceCheck::default(),
        }
    }
}

/// A `[texts]` file that could not be read.
#[derive(Debug, thiserror::Error)]
#[error("texts.{field}: cannot read {}: {source}", path.display())]
pub struct TextsError {
    /// The field naming the file, e.g. `consent`.
    pub field: &'static str,
    /// The file as resolved.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

impl TextsSection {
    /// Replaces every `{ file = ... }` text by the file's Markdown as `read` gives it (the shell's
    /// `std::fs::read_to_string`), resolving relative paths against `dir` (the study file's directory).
    pub fn load_files(
        &mut self,
        dir: &Path,
        read: &dyn Fn(&Path) -> std::io::Result<String>,
    ) -> Result<(), TextsError> {
        let fields: [(&'static str, &mut Text); 5] = [
            ("landing", &mut self.landing),
            ("consent", &mut self.consent),
            ("instructions", &mut self.instructions),
            ("debrief", &mut self.debrief),
            ("device", &mut self.device),
        ];
        for (field, text) in fields {
            if let Text::File(f) = text {
                let path = dir.join(&f.file);
                let md = read(&path).map_err(|source| TextsError {
                    field,
                    path: path.clone(),
                    source,
                })?;
                *text = Text::Inline(md);
            }
        }
        Ok(())
    }

    /// The participant-facing name of role id `role` (the id itself when neither the file nor
    /// the defaults name it).
    pub fn role(&self, role: &str) -> String {
        self.roles
            .get(role)
            .cloned()
            .or_else(|| {
                DEFAULT_ROLES
                    .iter()
                    .find(|(id, _)| *id == role)
                    .map(|(_, l)| l.to_string())
            })
            .unwrap_or_else(|| role.to_string())
    }
}

/// How long the study takes: the games' playing time from their steps and the tick, plus time
/// for reading, questions and the pauses between games.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Duration {
    /// Seconds of play: every game's steps × the tick.
    pub play_seconds: f64,
    /// Number of games (the practice game, every training round, the final games).
    pub games: u32,
    /// A fast participant's whole study, in whole minutes (rounded to the nearest).
    pub min_minutes: u32,
    /// A slow participant's whole study, in whole minutes (rounded up).
    pub max_minutes: u32,
    /// The longest a participant may wait in the waiting room for partners, in seconds (the
    /// condition with the most: `wait_s` before each game played with people); in `max_minutes`.
    pub wait_seconds: f64,
}

/// Reading and answering outside the games (consent, instructions, survey): fast, slow (seconds).
const READING_SECONDS: (f64, f64) = (60.0, 300.0);
/// The card before each game and the walk back after it: fast, slow (seconds).
const BETWEEN_GAMES_SECONDS: (f64, f64) = (5.0, 15.0);

/// The study's duration (the landing page's "about N minutes"). The default study: 2600 steps
/// at 150 ms are 6.5 minutes of play, 9 to 15 minutes in all; a walkthrough took 9.2.
pub fn duration(config: &StudyConfig) -> Duration {
    let tutorial = if config.tutorial.enabled {
        config.tutorial.steps
    } else {
        0
    };
    let steps = u64::from(tutorial)
        + u64::from(config.training_rounds()) * u64::from(config.training.round_steps)
        + u64::from(config.evaluation.games) * u64::from(config.evaluation.steps);
    let games =
        u32::from(config.tutorial.enabled) + config.training_rounds() + config.evaluation.games;
    let play_seconds = steps as f64 * config.study.tick_ms as f64 / 1000.0;
    // A group forms once for training in turn, and a room is joined before each final game.
    let wait_seconds = config
        .conditions
        .iter()
        .filter_map(|c| c.pairing.as_ref().filter(|p| p.group_size() >= 2))
        .map(|p| {
            let waits = config.evaluation.games + u32::from(p.in_turn());
            f64::from(p.wait_s) * f64::from(waits)
        })
        .fold(0.0, f64::max);
    let total = |reading: f64, between: f64| play_seconds + reading + between * f64::from(games);
    let fast = total(READING_SECONDS.0, BETWEEN_GAMES_SECONDS.0) / 60.0;
    let slow = (total(READING_SECONDS.1, BETWEEN_GAMES_SECONDS.1) + wait_seconds) / 60.0;
    Duration {
        play_seconds,
        games,
        min_minutes: fast.round().max(1.0) as u32,
        max_minutes: slow.ceil().max(1.0) as u32,
        wait_seconds,
    }
}

/// What `GET /study/api/texts` sends the pages: every text resolved, every role named.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PageTexts {
    /// The study's title.
    pub title: String,
    /// The landing page, placeholders filled in.
    pub landing: String,
    /// The consent form.
    pub consent: String,
    /// The instructions.
    pub instructions: String,
    /// The debrief.
    pub debrief: String,
    /// The device-check refusal page, placeholders filled in.
    pub device: String,
    /// The consent form's facts that are given, as (heading, text): researchers, contact, ethics
    /// approval, data retention, payment.
    pub facts: Vec<(String, String)>,
    /// Role id → participant-facing name, defaults included.
    pub roles: BTreeMap<String, String>,
    /// Tutorial task id → the checklist's line, defaults included.
    pub tasks: BTreeMap<String, String>,
    /// The device check.
    pub device_check: DeviceCheck,
    /// The computed duration.
    pub duration: Duration,
    /// Milliseconds per game step (for "seconds left").
    pub tick_ms: u64,
    /// The games every participant plays, for the progress indicator.
    pub schedule: Schedule,
    /// How long a game waits for the participant to press Start before it is called off
    /// (the server's `net.start_timeout_ms`; the server fills it in), for the game card.
    pub start_timeout_ms: Option<u64>,
}

/// The games of the study, by kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Schedule {
    /// Whether there is a practice game.
    pub tutorial: bool,
    /// Training games.
    pub training_games: u32,
    /// Rounds per training game.
    pub rounds_per_game: u32,
    /// Final (evaluation) games.
    pub evaluation_games: u32,
}

/// `{minutes}`, `{min_width}`, `{min_height}` filled in.
fn fill_placeholders(config: &StudyConfig, md: &str, minutes: &str) -> String {
    let c = &config.texts.device_check;
    md.replace("{minutes}", minutes)
        .replace("{min_width}", &c.min_width.to_string())
        .replace("{min_height}", &c.min_height.to_string())
}

/// The duration as the pages say it: "9 to 15", or "9" when both ends agree.
fn minutes_text(config: &StudyConfig) -> String {
    let d = duration(config);
    if d.min_minutes == d.max_minutes {
        d.min_minutes.to_string()
    } else {
        format!("{} to {}", d.min_minutes, d.max_minutes)
    }
}

/// The consent with [`PILOT_NOTE`] under it while researcher, contact or ethics is missing.
fn with_pilot_note(t: &TextsSection, consent: String) -> String {
    let missing: Vec<&str> = [
        ("researchers' names", &t.researcher),
        ("contact details", &t.contact),
        ("ethics approval", &t.ethics),
    ]
    .into_iter()
    .filter(|(_, v)| v.trim().is_empty())
    .map(|(k, _)| k)
    .collect();
    if missing.is_empty() {
        return consent;
    }
    let list = match missing.as_slice() {
        [one] => one.to_string(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
        [] => String::new(),
    };
    format!(
        "{}\n\n{}\n",
        consent.trim_end(),
        PILOT_NOTE.replace("{missing}", &list)
    )
}

/// The instructions as condition `c`'s participants read them: `{training}` and
/// `{final_partner}` are the condition's.
pub fn instructions_for(config: &StudyConfig, c: &crate::config::Condition) -> String {
    let (training, final_partner) = condition_placeholders(c);
    fill_placeholders(
        config,
        config.texts.instructions.markdown(),
        &minutes_text(config),
    )
    .replace("{training}", &training)
    .replace("{final_partner}", &final_partner)
}

impl PageTexts {
    /// The pages' texts of study `config`.
    pub fn of(config: &StudyConfig) -> PageTexts {
        let t = &config.texts;
        let d = duration(config);
        let minutes = if d.min_minutes == d.max_minutes {
            d.min_minutes.to_string()
        } else {
            format!("{} to {}", d.min_minutes, d.max_minutes)
        };
        let (training, final_partner) = neutral_placeholders(config);
        let fill = |text: &Text| {
            fill_placeholders(config, text.markdown(), &minutes)
                .replace("{training}", &training)
                .replace("{final_partner}", &final_partner)
        };
        let mut roles: BTreeMap<String, String> = DEFAULT_ROLES
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        roles.extend(t.roles.clone());
        let mut tasks: BTreeMap<String, String> = crate::tutorial::TutorialTask::ALL
            .iter()
            .map(|k| (k.id().to_string(), k.default_label().to_string()))
            .collect();
        tasks.extend(t.tasks.clone());
        PageTexts {
            title: t.title.clone(),
            landing: fill(&t.landing),
            consent: with_pilot_note(t, fill(&t.consent)),
            instructions: fill(&t.instructions),
            debrief: fill(&t.debrief),
            device: fill(&t.device),
            facts: [
                ("Researchers", &t.researcher),
                ("Contact", &t.contact),
                ("Ethics approval", &t.ethics),
                ("Data retention", &t.retention),
                ("Payment", &t.payment),
            ]
            .into_iter()
            .filter(|(_, v)| !v.is_empty())
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
            roles,
            tasks,
            device_check: t.device_check.clone(),
            duration: d,
            tick_ms: config.study.tick_ms,
            schedule: Schedule {
                tutorial: config.tutorial.enabled,
                training_games: config.training.games,
                rounds_per_game: config.training.rounds_per_game,
                evaluation_games: config.evaluation.games,
            },
            start_timeout_ms: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_study_lasts_9_to_15_minutes_with_6_5_of_play() {
        let c = StudyConfig::embedded().unwrap();
        let d = duration(&c);
        // 200 + 5×2×200 + 400 steps at 150 ms.
        assert_eq!(d.play_seconds, 390.0);
        assert_eq!(d.games, 12);
        assert_eq!((d.min_minutes, d.max_minutes), (9, 15));
        let p = PageTexts::of(&c);
        assert!(p.landing.contains("about 9 to 15 minutes"), "{}", p.landing);
        assert!(p.device.contains("900 × 600"), "{}", p.device);
    }

    #[test]
    fn duration_follows_the_tick_and_the_games() {
        let mut c = StudyConfig::embedded().unwrap();
        c.study.tick_ms = 300;
        c.tutorial.enabled = false;
        let d = duration(&c);
        assert_eq!(d.play_seconds, 2400.0 * 0.3);
        assert_eq!(d.games, 11);
    }

    #[test]
    fn texts_come_inline_or_from_a_file_next_to_the_study_file() {
        let text = format!(
            "{}\n[texts]\nresearcher = \"Dr R\"\nconsent = {{ file = \"c.md\" }}\n[texts.roles]\nfree = \"play as you like\"\n",
            crate::config::DEFAULT_TOML
        );
        let mut c = StudyConfig::parse("t.toml", &text).unwrap();
        assert_eq!(
            PageTexts::of(&c).facts,
            vec![("Researchers".to_string(), "Dr R".to_string())]
        );
        assert_eq!(c.texts.role("free"), "play as you like");
        assert_eq!(c.texts.role("delivery"), DEFAULT_ROLES[1].1);
        let dir = std::env::temp_dir().join(format!("coach-texts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let read = |p: &Path| std::fs::read_to_string(p);
        let err = c.texts.load_files(&dir, &read).unwrap_err();
        assert_eq!(err.field, "consent");
        assert!(err.to_string().contains("c.md"), "{err}");
        std::fs::write(dir.join("c.md"), "**Agree?**").unwrap();
        c.texts.load_files(&dir, &read).unwrap();
        // Contact and ethics are still missing: the pilot note says so under the file's text.
        let consent = PageTexts::of(&c).consent;
        assert!(
            consent.starts_with("**Agree?**\n\n*This is a pilot text")
                && consent.contains("their contact details and ethics approval"),
            "{consent}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_text_file_with_another_key_is_an_error() {
        let text = format!(
            "{}\n[texts]\nconsent = {{ file = \"c.md\", flie = \"d.md\" }}\n",
            crate::config::DEFAULT_TOML
        );
        assert!(StudyConfig::parse("t.toml", &text).is_err());
    }

    #[test]
    fn an_unknown_texts_key_is_an_error_naming_it() {
        let text = format!(
            "{}\n[texts]\nconsnet = \"x\"\n",
            crate::config::DEFAULT_TOML
        );
        let e = StudyConfig::parse("t.toml", &text).unwrap_err();
        assert!(e.to_string().contains("consnet"), "{e}");
    }
}
