//! The study file (TOML, docs/study-config.md): what every participant goes through, under which
//! conditions, and what they are asked at the end. [`StudyConfig::parse`] rejects a bad file with the
//! file, line, field path and reason; [`StudyConfig::embedded`] is the embedded `default-study.toml`.
//!
//! Unknown keys are errors, not ignored: a misspelt `round_step` silently falling back to a default
//! would run a whole study with the wrong game length. Names that other crates own (strategies,
//! estimators, layouts, bots) are checked through those crates, so the file cannot name something
//! the server would only fail on when the first participant arrives. Robot names are checked by a
//! [`RobotCheck`] the caller passes ([`StudyConfig::parse_with`]): the shell's full resolver, which
//! reads `plan:`/`onnx:` files and runs the learned partners, or [`BuiltinRobots`] (names alone, no
//! files, no tract), so this crate and its fuzzer build without the learned partners.

use crate::survey::SurveyItem;
use kitchen::Kitchen;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;
use teacher::EstimatorKind;
use teaching::{Curriculum, RobotPlan};

/// Whether a robot name of a study file builds a robot on the layout it plays: passed in by the
/// caller of [`StudyConfig::parse_with`], so that reading policy files and running ONNX robots stay
/// the shell's (any `Fn(&str, &Kitchen) -> Result<(), String>` is one).
pub trait RobotCheck {
    /// `Ok` if `name` builds a robot on `kitchen`, else why not.
    fn check(&self, name: &str, kitchen: &Kitchen) -> Result<(), String>;
}

impl<F: Fn(&str, &Kitchen) -> Result<(), String>> RobotCheck for F {
    fn check(&self, name: &str, kitchen: &Kitchen) -> Result<(), String> {
        self(name, kitchen)
    }
}

/// The game length a robot is built for when it is only checked: it sets only the lossless
/// encoding's urgency channel, which does not affect whether a policy fits.
pub const CHECK_HORIZON: u32 = 400;

/// The robots `bots` builds from their names alone: every `bots::NAMES` name with its parameters;
/// a `plan:`/`onnx:` name names a file, which this crate does not read, so it is refused.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuiltinRobots;

impl RobotCheck for BuiltinRobots {
    fn check(&self, name: &str, kitchen: &Kitchen) -> Result<(), String> {
        bots::build_with(name, kitchen, CHECK_HORIZON, &bots::NoFiles)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

/// The embedded default study file, used when the server is given none.
pub const DEFAULT_TOML: &str = include_str!("../default-study.toml");

/// A study file that cannot be used: where (file, line, field) and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct ConfigError {
    /// The file name (or `<default>`) given to [`StudyConfig::parse`].
    pub origin: String,
    /// 1-based line of the offending text, when the TOML parser knows it.
    pub line: Option<usize>,
    /// Field path such as `conditions[1].teacher`, when one field is to blame.
    pub field: Option<String>,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.reason)
    }
}

/// The whole study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// `[study]`: name, seed, tick.
    #[serde(default)]
    pub study: StudySection,
    /// `[completion]`: what the participant gets at the end.
    #[serde(default)]
    pub completion: CompletionSection,
    /// `[full]`: what a participant turned away by a full study gets (`study.target_per_condition`).
    #[serde(default)]
    pub full: FullSection,
    /// `[admin]`: the token of the admin pages.
    #[serde(default)]
    pub admin: AdminSection,
    /// `[prolific]`: whether Prolific's URL parameters are read.
    #[serde(default)]
    pub prolific: ProlificSection,
    /// `[links]`: the study secret, signed entry links, per-participant completion codes.
    #[serde(default)]
    pub links: crate::links::LinksSection,
    /// `[tutorial]`: the practice game before training.
    #[serde(default)]
    pub tutorial: TutorialSection,
    /// `[training]`: the teaching games.
    #[serde(default)]
    pub training: TrainingSection,
    /// `[evaluation]`: the games with the unseen partner.
    #[serde(default)]
    pub evaluation: EvaluationSection,
    /// `[[conditions]]`: the between-subjects conditions, in assignment-count order.
    pub conditions: Vec<Condition>,
    /// `[[survey]]`: the questionnaire after the evaluation, in display order.
    #[serde(default)]
    pub survey: Vec<SurveyItem>,
    /// `[texts]`: what the participant's pages say (consent, instructions, labels, device check).
    #[serde(default)]
    pub texts: crate::texts::TextsSection,
}

/// `[study]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StudySection {
    /// Name written into every record and log header.
    pub name: String,
    /// Seeds assignment tie-breaks, each participant's teacher draws and the robots' games.
    pub seed: u64,
    /// Tick period of every game in milliseconds (one kitchen step per tick).
    pub tick_ms: u64,
    /// Times a game cut short (disconnect, server restart) is offered again before it is skipped.
    pub max_attempts: u32,
    /// The least play a game needs to count: steps in which the participant's action was not
    /// `stay` (a key press that moved or interacted). A game played to its end with fewer is
    /// recorded as aborted (`too_little_play`), uses an attempt, and is flagged in the export.
    pub min_actions: u32,
    /// New participant ids one IP address may create per minute (`/study/api/enter`), beyond the
    /// server's general request limit; returning participants are never throttled.
    pub new_ids_per_ip_per_minute: u32,
    /// Participants wanted per condition: assignment fills the conditions below it, and once every
    /// condition has this many, new ids get the "this study is full" page (`[full]`). Absent: no
    /// limit. Everyone assigned counts, also who left midway.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_per_condition: Option<u32>,
    /// What happens when a game's `max_attempts` run out without one that counts.
    pub when_attempts_run_out: AttemptsRule,
}

/// The rule for a game whose every attempt was used up without one that counts (cut short, or too
/// little play): `offer-again`, `move-on` (flagged in the export) or `end:<completion code>`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum AttemptsRule {
    /// The game is offered again, however many attempts it takes.
    OfferAgain,
    /// The participant moves on to the next game; the game counts as skipped (flagged).
    #[default]
    MoveOn,
    /// The journey ends politely with this completion code (the survey is not shown).
    End(String),
}

impl TryFrom<String> for AttemptsRule {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        match s.as_str() {
            "offer-again" => Ok(AttemptsRule::OfferAgain),
            "move-on" => Ok(AttemptsRule::MoveOn),
            _ => match s.strip_prefix("end:") {
                Some(code) if !code.trim().is_empty() => Ok(AttemptsRule::End(code.to_string())),
                _ => Err(format!(
                    "{s:?} is not a rule; use \"offer-again\", \"move-on\" or \"end:<completion code>\""
                )),
            },
        }
    }
}

impl From<AttemptsRule> for String {
    fn from(r: AttemptsRule) -> String {
        match r {
            AttemptsRule::OfferAgain => "offer-again".into(),
            AttemptsRule::MoveOn => "move-on".into(),
            AttemptsRule::End(code) => format!("end:{code}"),
        }
    }
}

impl Default for StudySection {
    fn default() -> Self {
        StudySection {
            name: "coach".into(),
            seed: 20221214,
            tick_ms: 150,
            max_attempts: 2,
            min_actions: 1,
            new_ids_per_ip_per_minute: 30,
            target_per_condition: None,
            when_attempts_run_out: AttemptsRule::MoveOn,
        }
    }
}

/// `[completion]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompletionSection {
    /// Completion code shown on the last page (Prolific's `cc`); empty = none.
    pub code: String,
    /// Where the last page sends the participant (e.g. Prolific's completion URL), `{code}` replaced
    /// by the participant's completion code; empty = nowhere.
    pub redirect_url: String,
}

/// The documented default code, also when `[completion]` is left out.
impl Default for CompletionSection {
    fn default() -> Self {
        CompletionSection {
            code: "COACH-DONE".into(),
            redirect_url: String::new(),
        }
    }
}

/// `[full]`: the page of a participant who arrives when every condition has reached
/// `study.target_per_condition` (a recruiting platform's "returned" flow).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FullSection {
    /// The code shown on the page (e.g. Prolific's code for returned or screened-out
    /// participants); empty = none.
    pub code: String,
    /// Where the page sends the participant, `{code}` replaced by the code; empty = nowhere.
    pub redirect_url: String,
}

/// `[admin]`: the admin token, given directly or (better) through an environment variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdminSection {
    /// The token itself (at least 16 characters); empty = read `token_env`.
    pub token: String,
    /// Name of the environment variable holding the token.
    pub token_env: String,
}

impl Default for AdminSection {
    fn default() -> Self {
        AdminSection {
            token: String::new(),
            token_env: "COACH_ADMIN_TOKEN".into(),
        }
    }
}

/// `[prolific]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProlificSection {
    /// Read `PROLIFIC_PID`, `STUDY_ID`, `SESSION_ID` from the entry URL.
    pub enabled: bool,
    /// Refuse entry without `PROLIFIC_PID` (a Prolific-only study; `?participant=` is not accepted).
    pub required: bool,
}

impl Default for ProlificSection {
    fn default() -> Self {
        ProlificSection {
            enabled: true,
            required: false,
        }
    }
}

/// `[tutorial]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TutorialSection {
    /// Whether there is a tutorial game at all.
    pub enabled: bool,
    /// Layout name or path.
    pub layout: String,
    /// Length in steps.
    pub steps: u32,
    /// The robot's `bots` name.
    pub robot: String,
    /// The participant's player index.
    pub human: usize,
    /// The checklist the participant must do in the practice game, in order (`crate::tutorial`);
    /// a game that leaves one undone is offered again. Empty: no checklist.
    pub tasks: Vec<crate::tutorial::TutorialTask>,
    /// Seconds after the practice game is first offered from which the participant may skip it
    /// (an unfinished checklist included); absent: never.
    pub skip_after_s: Option<u32>,
}

impl Default for TutorialSection {
    fn default() -> Self {
        TutorialSection {
            enabled: true,
            layout: "cramped_room".into(),
            steps: 200,
            robot: "stay".into(),
            human: 0,
            tasks: Vec::new(),
            skip_after_s: None,
        }
    }
}

/// `[training]`: `games` games of `rounds_per_game` teaching rounds of `round_steps` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingSection {
    /// Layout name or path.
    pub layout: String,
    /// Number of training games.
    pub games: u32,
    /// Teaching rounds per game (the teacher picks the role anew each round).
    pub rounds_per_game: u32,
    /// Length of one round in steps (a game is `rounds_per_game × round_steps` steps).
    pub round_steps: u32,
    /// The participant's player index.
    pub human: usize,
}

impl Default for TrainingSection {
    fn default() -> Self {
        TrainingSection {
            layout: "teaching_kitchen".into(),
            games: 5,
            rounds_per_game: 2,
            round_steps: 200,
            human: 0,
        }
    }
}

/// `[evaluation]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationSection {
    /// Layout name or path.
    pub layout: String,
    /// Number of evaluation games.
    pub games: u32,
    /// Length of one game in steps.
    pub steps: u32,
    /// The unseen partner's `bots` name (must not be a robot of the tutorial or of any condition).
    pub partner: String,
    /// The participant's player index.
    pub human: usize,
}

impl Default for EvaluationSection {
    fn default() -> Self {
        EvaluationSection {
            layout: "teaching_kitchen".into(),
            games: 1,
            steps: 400,
            partner: "greedy".into(),
            human: 0,
        }
    }
}

/// `[[conditions]]`: one between-subjects condition and its teacher.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Name used in records, exports and assignment counts.
    pub name: String,
    /// The rounds' rule: a teacher strategy or a baseline label (`teaching::Curriculum`).
    pub teacher: CurriculumName,
    /// The teacher's estimator (`filter` or `map`).
    #[serde(default = "default_estimator")]
    pub estimator: EstimatorName,
    /// Initial interleaved practices per role (adaptive strategies only).
    #[serde(default = "default_init")]
    pub init_per_skill: usize,
    /// In practice rounds the robot plays the other role's expert (true) or its plain bot.
    #[serde(default = "default_true")]
    pub robot_expert: bool,
    /// The robot under the `fully-assistive` label.
    #[serde(default = "default_assist_robot")]
    pub assist_robot: String,
    /// The robot under the `random-actions` label.
    #[serde(default = "default_random_robot")]
    pub random_robot: String,
    /// Who plays the condition's games and how people are grouped (`crate::pairing`); absent: one
    /// participant beside the robots.
    #[serde(default)]
    pub pairing: Option<crate::pairing::Pairing>,
    /// `[conditions.texts]`: this condition's `{training}` and `{final_partner}` wording.
    #[serde(default)]
    pub texts: crate::texts::ConditionTexts,
}

fn default_estimator() -> EstimatorName {
    EstimatorName(EstimatorKind::Filter)
}
fn default_init() -> usize {
    2
}
fn default_true() -> bool {
    true
}
fn default_assist_robot() -> String {
    "expert".into()
}
fn default_random_robot() -> String {
    "random6".into()
}

impl Condition {
    /// Every robot this condition can put beside the participant in training.
    pub fn robots(&self) -> Vec<String> {
        match self.teacher.0.plan() {
            RobotPlan::FullyAssistive => vec![self.assist_robot.clone()],
            RobotPlan::RandomActions => vec![self.random_robot.clone()],
            RobotPlan::Practice => teaching::Role::ALL
                .iter()
                .map(|r| teaching::partner_for(*r, self.robot_expert).to_string())
                .collect(),
        }
    }
}

/// A teacher strategy or baseline name in the file, checked by the teaching crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct CurriculumName(pub Curriculum);

impl TryFrom<String> for CurriculumName {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        Curriculum::from_str(&s)
            .map(CurriculumName)
            .map_err(|e| e.to_string())
    }
}

impl From<CurriculumName> for String {
    fn from(s: CurriculumName) -> String {
        s.0.name().to_string()
    }
}

/// An estimator name in the file, checked by the teacher crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct EstimatorName(pub EstimatorKind);

impl TryFrom<String> for EstimatorName {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        EstimatorKind::from_str(&s)
            .map(EstimatorName)
            .map_err(|e| e.to_string())
    }
}

impl From<EstimatorName> for String {
    fn from(s: EstimatorName) -> String {
        s.0.name().to_string()
    }
}

impl StudyConfig {
    /// The embedded default study (`default-study.toml`), checked like any other file (its layouts
    /// are looked up at run time, so a broken `./layouts` file of the same name is reported, not hidden).
    pub fn embedded() -> Result<StudyConfig, ConfigError> {
        StudyConfig::parse("<default>", DEFAULT_TOML)
    }

    /// Parses and checks a study file; layouts are looked up as `layouts::find` does with no extra
    /// directories (`./layouts`, then the built-in set), robots are [`BuiltinRobots`].
    pub fn parse(origin: &str, text: &str) -> Result<StudyConfig, ConfigError> {
        StudyConfig::parse_with_dirs(origin, text, &[])
    }

    /// Like [`StudyConfig::parse`], also searching `layout_dirs` (the server's `layout_dirs`) for layouts.
    pub fn parse_with_dirs(
        origin: &str,
        text: &str,
        layout_dirs: &[PathBuf],
    ) -> Result<StudyConfig, ConfigError> {
        StudyConfig::parse_with(origin, text, layout_dirs, &BuiltinRobots)
    }

    /// Like [`StudyConfig::parse_with_dirs`], with every robot name checked by `robots` (the shell
    /// passes the full `bots` resolver, reading `plan:`/`onnx:` files).
    pub fn parse_with(
        origin: &str,
        text: &str,
        layout_dirs: &[PathBuf],
        robots: &dyn RobotCheck,
    ) -> Result<StudyConfig, ConfigError> {
        let de = toml::Deserializer::new(text);
        let config: StudyConfig = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            ConfigError {
                origin: origin.to_string(),
                line: inner.span().map(|s| line_of(text, s.start)),
                field: (path != "." && !path.is_empty()).then_some(path),
                reason: inner.message().trim().to_string(),
            }
        })?;
        crate::validate::check(&config, layout_dirs, robots).map_err(|(field, reason)| {
            ConfigError {
                origin: origin.to_string(),
                line: None,
                field: Some(field),
                reason,
            }
        })?;
        Ok(config)
    }

    /// The condition called `name`, with its index.
    pub fn condition(&self, name: &str) -> Option<(usize, &Condition)> {
        self.conditions
            .iter()
            .enumerate()
            .find(|(_, c)| c.name == name)
    }

    /// The condition names in file order (the order of assignment counts).
    pub fn condition_names(&self) -> Vec<String> {
        self.conditions.iter().map(|c| c.name.clone()).collect()
    }

    /// Total teaching rounds a participant plays (`games × rounds_per_game`).
    pub fn training_rounds(&self) -> u32 {
        self.training.games * self.training.rounds_per_game
    }

    /// The admin token: `admin.token` if set, else the variable `admin.token_env` as read by `env`
    /// (the server passes `|k| std::env::var(k).ok()`); `None` disables the admin pages.
    pub fn admin_token(&self, env: impl Fn(&str) -> Option<String>) -> Option<String> {
        if !self.admin.token.is_empty() {
            return Some(self.admin.token.clone());
        }
        if self.admin.token_env.is_empty() {
            return None;
        }
        env(&self.admin.token_env).filter(|t| !t.trim().is_empty())
    }
}

/// 1-based line number of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
