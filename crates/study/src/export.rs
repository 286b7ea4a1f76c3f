//! A whole study as tidy tables, one per kind of thing, one row per thing: participants, games,
//! steps, teacher decisions, survey answers. [`tables`] reads a data directory (records and session
//! logs) without writing to it; [`Tables::write_csv`] writes one CSV per table.
//!
//! Every row carries `participant` and `condition` so each table stands on its own in R or pandas.
//! A bad file does not stop the export: a record that does not parse, or a missing or unreadable
//! log, becomes a row of the `errors` table naming the participant, the file and the reason, and
//! everything else is exported as usual (so one cut-off record cannot hold the whole study hostage).

use crate::lobby::{read_events, LobbyEvent, LOBBY_LOG};
use crate::record::{GameOutcome, Stage, StudyRecord};
use crate::store::{participant_dir, read_records, StoreError};
use serde::Serialize;
use std::path::{Path, PathBuf};

mod preview;
pub use preview::{TablePreview, PREVIEW_CELL_CHARS, PREVIEW_ROWS};

/// Why a study cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Listing the participants failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A file could not be read or written.
    #[error("{}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A record or log that does not parse.
    #[error("{}: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// One participant.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ParticipantRow {
    /// Participant id.
    pub participant: String,
    /// Condition name (empty before consent).
    pub condition: String,
    /// The assignment's reason.
    pub assignment_reason: String,
    /// Prolific study id, if any.
    pub prolific_study: String,
    /// Prolific session id, if any.
    pub prolific_session: String,
    /// Consent answer (empty if not given).
    pub consent: Option<bool>,
    /// Current stage.
    pub stage: String,
    /// When the record was created (ms since epoch).
    pub created_ms: u64,
    /// When the study was completed.
    pub completed_ms: Option<u64>,
    /// Game attempts played or pending.
    pub games: usize,
    /// Games moved past without one counted attempt (cut short, never started, too little play).
    pub skipped_games: usize,
    /// Whether the participant skipped any game: check them before paying or analysing.
    pub flagged: bool,
    /// Times they waited in the waiting room for a partner.
    pub waits: usize,
    /// The waiting room's fallback they got (`robot:<name>`, `retry`, `end:<code>`), if any: their
    /// game with a partner was not played with one.
    pub fallback: String,
    /// Times the device check refused this id's browser (a phone, a small window) before it got
    /// this far.
    pub device_refusals: usize,
}

/// One game attempt.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GameRow {
    /// Participant id.
    pub participant: String,
    /// Condition name.
    pub condition: String,
    /// `tutorial`, `training`, `evaluation`.
    pub kind: String,
    /// Game number within the kind (1-based; 0 for the tutorial).
    pub game: u32,
    /// Round within a training game (0 otherwise).
    pub round: u32,
    /// Attempt (1-based).
    pub attempt: u32,
    /// Log file name.
    pub log: String,
    /// Layout.
    pub layout: String,
    /// Horizon in steps.
    pub horizon: u32,
    /// Participant's player index.
    pub human: usize,
    /// The robots that played beside the participant (`bots` names, comma-separated; empty
    /// when only people did).
    pub robot: String,
    /// Who played the other seats: participant ids or robot names, `;`-separated in player order.
    pub partner: String,
    /// What each partner is, `participant` or `robot`, `;`-separated like `partner`.
    pub partner_kind: String,
    /// The participant's role label.
    pub human_role: String,
    /// In a training round played in turn: the member the teacher taught (this participant in
    /// their own round; empty when trained alone).
    pub student: String,
    /// `finished`, `aborted` or `pending`.
    pub status: String,
    /// Abort reason.
    pub abort_reason: String,
    /// Start time.
    pub started_ms: Option<u64>,
    /// End time.
    pub ended_ms: Option<u64>,
    /// Steps played.
    pub steps: Option<u32>,
    /// Team soups.
    pub soups: Option<u32>,
    /// Team score.
    pub sparse_total: Option<f64>,
    /// Participant's output in the observed role.
    pub human_output: Option<u32>,
    /// The role expert's mean output.
    pub expert_output: Option<f64>,
    /// The teacher's observation.
    pub v: Option<f64>,
    /// A practice game's checklist tasks found done in its log, `;`-separated (empty otherwise).
    pub tasks_done: String,
}

/// One step of one logged game.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StepRow {
    /// Participant id.
    pub participant: String,
    /// Condition name.
    pub condition: String,
    /// Log file name.
    pub log: String,
    /// Step index.
    pub t: u32,
    /// Participant's action.
    pub human_action: String,
    /// The robot's action (empty when the other seat is a person).
    pub robot_action: String,
    /// The other participant's action, when a person played the other seat.
    pub partner_action: String,
    /// Team sparse reward this step.
    pub sparse: f64,
    /// Participant's events, `;`-separated.
    pub human_events: String,
    /// The robot's events, `;`-separated (empty when the other seat is a person).
    pub robot_events: String,
    /// The other participant's events, `;`-separated, when a person played the other seat.
    pub partner_events: String,
}

/// One device-check refusal (`device-refusals.jsonl`): a recruit sent away before consent.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RefusalRow {
    /// The participant id of the entry link (unverified), if it had one.
    pub participant: String,
    /// When it was recorded (ms since epoch, server clock).
    pub at: u64,
    /// The page's reasons, `;`-separated (`small-window`, `touch-only`, `old-browser`).
    pub reasons: String,
    /// Window width in CSS pixels.
    pub width: u32,
    /// Window height in CSS pixels.
    pub height: u32,
    /// The browser's user agent.
    pub user_agent: String,
}

/// One teacher decision (one training round attempt).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DecisionRow {
    /// Participant id.
    pub participant: String,
    /// Condition name.
    pub condition: String,
    /// Training game.
    pub game: u32,
    /// Round within it.
    pub round: u32,
    /// Attempt.
    pub attempt: u32,
    /// 0-based teaching round.
    pub teacher_round: u32,
    /// Observations the teacher had.
    pub observed: u32,
    /// The participant's role in the round, as `games.csv`'s `human_role` says (`free` in a
    /// fully-assistive round, `whole task` in a random-actions one).
    pub role: String,
    /// The skill the teacher chose (`ingredients`, `delivery`); the role only in a practice round.
    pub skill: String,
    /// `practice`, `fully-assistive`, `random-actions`.
    pub plan: String,
    /// `initial`, `adaptive`, `fixed`.
    pub phase: String,
    /// E\[P\] for ingredients before the round.
    pub p_ingredients: Option<f64>,
    /// E\[P\] for delivery before the round.
    pub p_delivery: Option<f64>,
    /// The v the round then produced (empty if aborted or pending).
    pub v: Option<f64>,
}

/// One survey answer.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SurveyRow {
    /// Participant id.
    pub participant: String,
    /// Condition name.
    pub condition: String,
    /// Item id.
    pub item: String,
    /// The answer (a Likert point or the text).
    pub answer: String,
    /// Submission time.
    pub at: u64,
}

/// One file the export could not use.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ErrorRow {
    /// Participant id (the directory name).
    pub participant: String,
    /// The file, relative to the data directory (`participants/<id>/study.json`).
    pub file: String,
    /// Why it was skipped.
    pub reason: String,
}

/// A study as tables.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tables {
    /// `participants.csv`.
    pub participants: Vec<ParticipantRow>,
    /// `games.csv`.
    pub games: Vec<GameRow>,
    /// `steps.csv`.
    pub steps: Vec<StepRow>,
    /// `decisions.csv`.
    pub decisions: Vec<DecisionRow>,
    /// `surveys.csv`.
    pub surveys: Vec<SurveyRow>,
    /// `device_refusals.csv`: the device check's refusals.
    pub device_refusals: Vec<RefusalRow>,
    /// `errors.csv`: files that were skipped, and why.
    pub errors: Vec<ErrorRow>,
}

/// Reads every participant of the data directory `data_dir` into tables (participants sorted by id,
/// games in the order played). A record that cannot be read or parsed, and a finished game whose log
/// is missing or unreadable, go into [`Tables::errors`]; only an unlistable directory is an error.
pub fn tables(data_dir: &Path) -> Result<Tables, ExportError> {
    let mut t = Tables::default();
    for (id, record) in read_records(data_dir)? {
        let dir = participant_dir(data_dir, &id);
        let rel = |name: &str| format!("participants/{id}/{name}");
        match record {
            Ok(record) => add_record(&mut t, &record, &dir, &rel),
            Err(e) => t.error(id.as_str(), rel("study.json"), e),
        }
    }
    match crate::store::read_refusals(data_dir) {
        Ok(lines) => {
            t.device_refusals = lines
                .into_iter()
                .map(|l| RefusalRow {
                    participant: l.refusal.participant.unwrap_or_default(),
                    at: l.at,
                    reasons: l.refusal.reasons.join(";"),
                    width: l.refusal.width,
                    height: l.refusal.height,
                    user_agent: l.refusal.user_agent,
                })
                .collect();
            for p in &mut t.participants {
                p.device_refusals = t
                    .device_refusals
                    .iter()
                    .filter(|r| r.participant == p.participant)
                    .count();
            }
        }
        Err(reason) => t.error(
            "",
            crate::refusals::REFUSALS_FILE.to_string(),
            // The reason names the server's path: keep only what follows it.
            reason
                .split_once(": ")
                .map_or(reason.clone(), |(_, r)| r.to_string()),
        ),
    }
    Ok(t)
}

impl Tables {
    fn error(&mut self, participant: &str, file: String, reason: String) {
        self.errors.push(ErrorRow {
            participant: participant.to_string(),
            file,
            reason,
        });
    }
}

fn add_record(t: &mut Tables, r: &StudyRecord, dir: &Path, rel: &dyn Fn(&str) -> String) {
    let pid = r.participant.to_string();
    let lobby = match crate::append::read_text(&dir.join(LOBBY_LOG)) {
        Ok(text) => read_events(&text.unwrap_or_default()),
        Err(e) => {
            t.error(&pid, rel(LOBBY_LOG), e.to_string());
            Vec::new()
        }
    };
    let condition = r
        .condition
        .as_ref()
        .map(|a| a.condition.clone())
        .unwrap_or_default();
    t.participants.push(ParticipantRow {
        participant: pid.clone(),
        condition: condition.clone(),
        assignment_reason: r
            .condition
            .as_ref()
            .map(|a| a.reason.clone())
            .unwrap_or_default(),
        prolific_study: r
            .prolific
            .as_ref()
            .map(|p| p.study_id.clone())
            .unwrap_or_default(),
        prolific_session: r
            .prolific
            .as_ref()
            .map(|p| p.session_id.clone())
            .unwrap_or_default(),
        consent: r.consent.as_ref().map(|c| c.agreed),
        stage: r.stage.name().to_string(),
        created_ms: r.created_ms,
        completed_ms: r
            .completion
            .as_ref()
            .map(|c| c.at)
            .filter(|_| r.stage == Stage::Complete),
        games: r.games.len(),
        skipped_games: r.skipped_games(),
        flagged: r.skipped_games() > 0,
        waits: lobby
            .iter()
            .filter(|e| matches!(e, LobbyEvent::Waiting { .. }))
            .count(),
        fallback: lobby
            .iter()
            .rev()
            .find_map(|e| match e {
                LobbyEvent::Fallback { fallback, .. } => Some(fallback.to_string()),
                _ => None,
            })
            .unwrap_or_default(),
        device_refusals: 0, // counted once the refusals are read
    });
    for g in &r.games {
        let (game, round) = match g.slot {
            crate::record::Slot::Tutorial => (0, 0),
            crate::record::Slot::Training { game, round } => (game, round),
            crate::record::Slot::Evaluation { game } => (game, 0),
        };
        let result = match &g.outcome {
            Some(GameOutcome::Finished(res)) => Some(res),
            _ => None,
        };
        let (status, abort_reason) = match &g.outcome {
            None => ("pending", String::new()),
            Some(GameOutcome::Finished(_)) => ("finished", String::new()),
            Some(GameOutcome::Aborted { reason }) => ("aborted", reason.clone()),
        };
        t.games.push(GameRow {
            participant: pid.clone(),
            condition: condition.clone(),
            kind: g.slot.kind().to_string(),
            game,
            round,
            attempt: g.attempt,
            log: g.log.clone(),
            layout: g.layout.clone(),
            horizon: g.horizon,
            human: g.human,
            robot: g.robot.clone(),
            partner: partner_names(g).0,
            partner_kind: partner_names(g).1,
            human_role: g.roles.get(g.human).cloned().unwrap_or_default(),
            student: g
                .student
                .as_ref()
                .map(|s| s.to_string())
                .unwrap_or_default(),
            status: status.to_string(),
            abort_reason,
            started_ms: g.started_ms,
            ended_ms: g.ended_ms,
            steps: result.map(|x| x.steps),
            soups: result.map(|x| x.soups),
            sparse_total: result.map(|x| x.sparse_total),
            human_output: result.and_then(|x| x.human_output),
            expert_output: result.and_then(|x| x.expert_output),
            v: result.and_then(|x| x.v),
            tasks_done: result.map_or_else(String::new, |x| {
                let ids: Vec<&str> = x.tasks_done.iter().map(|t| t.id()).collect();
                ids.join(";")
            }),
        });
        if let Some(d) = &g.decision {
            t.decisions.push(DecisionRow {
                participant: pid.clone(),
                condition: condition.clone(),
                game,
                round,
                attempt: g.attempt,
                teacher_round: d.teacher_round,
                observed: d.observed,
                role: g.roles.get(g.human).cloned().unwrap_or_default(),
                skill: d.role.clone(),
                plan: d.plan.clone(),
                phase: d.phase.clone(),
                p_ingredients: d.p.first().copied(),
                p_delivery: d.p.get(1).copied(),
                v: result.and_then(|x| x.v),
            });
        }
        // A finished game must have its log; an aborted one may have died before writing any.
        let log = dir.join(&g.log);
        if result.is_some() || (g.outcome.is_some() && log.is_file()) {
            if let Err(e) = add_steps(t, &pid, &condition, g.human, &log) {
                let reason = match e {
                    ExportError::Io { source, .. } => source.to_string(),
                    ExportError::Parse { reason, .. } => reason,
                    other => other.to_string(),
                };
                t.error(&pid, rel(&g.log), reason);
            }
        }
    }
    if let Some(s) = &r.survey {
        for (item, answer) in &s.answers {
            t.surveys.push(SurveyRow {
                participant: pid.clone(),
                condition: condition.clone(),
                item: item.clone(),
                answer: answer.as_cell(),
                at: s.at,
            });
        }
    }
}

/// A game's partners as (`;`-separated names, `;`-separated kinds); a record from before
/// partners were noted names its robot.
fn partner_names(g: &crate::record::GameRecord) -> (String, String) {
    if g.partners.is_empty() {
        return if g.robot.is_empty() {
            (String::new(), String::new())
        } else {
            (g.robot.clone(), "robot".into())
        };
    }
    let names: Vec<&str> = g.partners.iter().map(|p| p.name.as_str()).collect();
    let kinds: Vec<&str> = g.partners.iter().map(|p| p.kind.name()).collect();
    (names.join(";"), kinds.join(";"))
}

/// Appends the steps of one log (a cut-off last line is tolerated, as the reader does).
fn add_steps(
    t: &mut Tables,
    pid: &str,
    condition: &str,
    human: usize,
    path: &Path,
) -> Result<(), ExportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ExportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let log = sessionlog::read(&text).map_err(|e| ExportError::Parse {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let robot = 1 - human.min(1);
    // The other seat is a person's in a game several people played: their keys are no robot's.
    let person = log.header.agents.get(robot).is_some_and(|a| a == "human");
    let action = |s: &sessionlog::StepRecord, i: usize| {
        s.joint_action
            .get(i)
            .map(|a| format!("{a:?}").to_lowercase())
            .unwrap_or_default()
    };
    let events = |s: &sessionlog::StepRecord, i: usize| {
        s.events_by_agent
            .get(i)
            .map(|e| e.iter().map(|ev| ev.name()).collect::<Vec<_>>().join(";"))
            .unwrap_or_default()
    };
    for s in &log.steps {
        t.steps.push(StepRow {
            participant: pid.to_string(),
            condition: condition.to_string(),
            log: name.clone(),
            t: s.t,
            human_action: action(s, human),
            sparse: s.sparse_r_by_agent.iter().sum(),
            human_events: events(s, human),
            ..if person {
                StepRow {
                    partner_action: action(s, robot),
                    partner_events: events(s, robot),
                    ..StepRow::default()
                }
            } else {
                StepRow {
                    robot_action: action(s, robot),
                    robot_events: events(s, robot),
                    ..StepRow::default()
                }
            }
        });
    }
    Ok(())
}

impl Tables {
    /// Writes `participants.csv`, `games.csv`, `steps.csv`, `decisions.csv`, `surveys.csv`,
    /// `device_refusals.csv` and `errors.csv` into `dir` (created if needed); returns the paths written.
    pub fn write_csv(&self, dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
        std::fs::create_dir_all(dir).map_err(|source| ExportError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        Ok(vec![
            write_table(dir, "participants.csv", &self.participants)?,
            write_table(dir, "games.csv", &self.games)?,
            write_table(dir, "steps.csv", &self.steps)?,
            write_table(dir, "decisions.csv", &self.decisions)?,
            write_table(dir, "surveys.csv", &self.surveys)?,
            write_table(dir, "device_refusals.csv", &self.device_refusals)?,
            write_table(dir, "errors.csv", &self.errors)?,
        ])
    }
}

/// Writes one table; an empty table still gets its header row. Every cell goes through
/// [`report::safe_cell`].
fn write_table<R: Serialize + Default>(
    dir: &Path,
    name: &str,
    rows: &[R],
) -> Result<PathBuf, ExportError> {
    let path = dir.join(name);
    let fail = |reason: String| ExportError::Parse {
        path: path.clone(),
        reason,
    };
    let (header, records) = safe_records(rows).map_err(fail)?;
    let mut w = csv::Writer::from_path(&path).map_err(|e| fail(e.to_string()))?;
    w.write_record(&header).map_err(|e| fail(e.to_string()))?;
    for cells in &records {
        w.write_record(cells.iter().map(|c| c.as_bytes()))
            .map_err(|e| fail(e.to_string()))?;
    }
    w.flush().map_err(|source| ExportError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// A table's column names and its rows' cells as the CSV file holds them: serde names the columns
/// and spells the cells, and each cell goes through [`report::safe_cell`]. Shared by the file and
/// the admin page's preview, so the two cannot differ.
fn safe_records<R: Serialize + Default>(
    rows: &[R],
) -> Result<(Vec<String>, Vec<Vec<String>>), String> {
    // The rows are written to memory first and read back as plain records, so each cell can be
    // made safe before it reaches the file.
    let mut plain = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        // serde names the columns only with a row: take them from a default row's header.
        plain.serialize(R::default()).map_err(|e| e.to_string())?;
    }
    for r in rows {
        plain.serialize(r).map_err(|e| e.to_string())?;
    }
    let plain = plain.into_inner().map_err(|e| e.to_string())?;
    let mut read = csv::Reader::from_reader(plain.as_slice());
    let header = read.headers().map_err(|e| e.to_string())?;
    let header = header.iter().map(str::to_string).collect();
    let mut records = Vec::new();
    if !rows.is_empty() {
        for record in read.records() {
            let record = record.map_err(|e| e.to_string())?;
            records.push(
                record
                    .iter()
                    .map(|c| report::safe_cell(c).into_owned())
                    .collect(),
            );
        }
    }
    Ok((header, records))
}
