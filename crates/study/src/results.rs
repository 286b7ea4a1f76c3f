//! A study's result from its data directory: each completed participant's measures (from their
//! record and their games' session logs), the report of crate `analysis`, and its three files:
//! `report.json`, `measures.csv` (one row per participant) and `report.html` (self-contained,
//! its figures inline as SVG from crate `plot`). `coach study report` writes them; the admin
//! page's Results section shows the same from the live data directory.
//!
//! Which games count (issue 20): completed participants only; every training round and the last
//! evaluation game that was played to its horizon (the log's end reason `horizon`); aborted attempts
//! are left out. A participant who skipped a game (flagged), whose journey the waiting room ended,
//! or who has no complete evaluation is excluded and counted. Training games are numbered over the
//! whole training: round r of training game g is game (g − 1)·R + r, with R the largest round
//! number in the data.
//!
//! Reads files, writes none (the caller writes [`Files`]); a log that cannot be read makes the
//! participant's game not complete and is named in [`Results::problems`].

use crate::record::{GameOutcome, Slot, Stage, StudyRecord};
use crate::store::{participant_dir, read_records, StoreError};
use analysis::report::{DecisionMeasure, GameMeasure, ParticipantMeasures, Report};
use analysis::strategy::{self, Cell, Chef, Frame, Held};
use sessionlog::EndReason;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

/// The skill names of the teacher's P, by skill index (`DecisionRecord::p`).
pub const SKILLS: [&str; 2] = ["ingredients", "delivery"];

/// A data directory's measures and report.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// `report.json`.
    pub report: Report,
    /// Every completed participant's measures (excluded ones too), sorted by id.
    pub measures: Vec<ParticipantMeasures>,
    /// Files that could not be used, and why (`participants/<id>/<file>: reason`).
    pub problems: Vec<String>,
}

/// The three files of a report, as bytes to write.
#[derive(Clone, Debug, PartialEq)]
pub struct Files {
    /// `report.json`.
    pub json: String,
    /// `measures.csv`.
    pub csv: String,
    /// `report.html`.
    pub html: String,
}

/// One row of `measures.csv`.
#[derive(Debug, serde::Serialize)]
struct MeasureRow<'a> {
    participant: &'a str,
    condition: &'a str,
    included: bool,
    excluded_because: &'a str,
    training_games: usize,
    training_mean_score: Option<f64>,
    found_in_training: bool,
    training_human_share: Option<f64>,
    evaluation_score: Option<f64>,
    used_in_evaluation: Option<bool>,
    evaluation_human_share: Option<f64>,
}

/// Reads the data directory `data` (records and logs; nothing is written).
pub fn read(data: &Path) -> Result<Results, StoreError> {
    let mut records = Vec::new();
    let mut problems = Vec::new();
    for (id, record) in read_records(data)? {
        match record {
            Ok(r) => records.push(r),
            Err(e) => problems.push(format!("participants/{id}/study.json: {e}")),
        }
    }
    // Condition order: the study file's, as the assignments recorded it.
    let mut order: BTreeMap<usize, String> = BTreeMap::new();
    let mut study = String::from("coach");
    for r in &records {
        study.clone_from(&r.study);
        if let Some(a) = &r.condition {
            order.entry(a.index).or_insert_with(|| a.condition.clone());
        }
    }
    let conditions: Vec<String> = order.into_values().collect();
    let rounds = records
        .iter()
        .flat_map(|r| r.games.iter())
        .filter_map(|g| match g.slot {
            Slot::Training { round, .. } => Some(round),
            _ => None,
        })
        .max()
        .unwrap_or(1);
    let mut measures = Vec::new();
    for r in records.iter().filter(|r| r.stage == Stage::Complete) {
        let dir = participant_dir(data, &r.participant);
        measures.push(participant(r, &dir, rounds, &mut problems));
    }
    let report = analysis::compute(&study, &conditions, &measures);
    Ok(Results {
        report,
        measures,
        problems,
    })
}

/// A complete game's measure from its log, or why it is not one.
fn game_measure(path: &Path, human: usize, game: u32) -> Result<Option<GameMeasure>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let log = sessionlog::read(&text).map_err(|e| e.to_string())?;
    let Some(end) = &log.end else {
        return Ok(None);
    };
    if end.reason != EndReason::Horizon {
        return Ok(None);
    }
    let counters: BTreeSet<Cell> = log
        .header
        .layout
        .grid
        .iter()
        .enumerate()
        .flat_map(|(y, row)| {
            row.chars()
                .enumerate()
                .filter(|(_, c)| *c == 'X')
                .map(move |(x, _)| (x as i64, y as i64))
        })
        .collect();
    let mut frames = vec![frame(&log.header.start_state).map_err(|e| format!("start_state: {e}"))?];
    let mut potting = Vec::new();
    for s in &log.steps {
        let state = s
            .state
            .as_ref()
            .ok_or_else(|| format!("step {}: no state (the strategy needs every step's)", s.t))?;
        frames.push(frame(state).map_err(|e| format!("step {}: state: {e}", s.t))?);
        potting.push(
            s.events_by_agent
                .get(human)
                .is_some_and(|e| e.iter().any(|ev| ev == kitchen::Event::PottingOnion)),
        );
    }
    let count = strategy::count(&frames, &potting, human, &counters);
    let mine = end.sparse_by_agent.get(human).copied().unwrap_or(0.0);
    let total = end.sparse_total;
    Ok(Some(GameMeasure {
        game,
        score: total,
        human_share: if total == 0.0 { 0.0 } else { mine / total },
        strategy: count.uses_strategy(),
    }))
}

/// A `to_dict` state reduced to the strategy's frame.
fn frame(state: &serde_json::Value) -> Result<Frame, String> {
    #[derive(serde::Deserialize)]
    struct Obj {
        name: String,
        position: (i64, i64),
    }
    #[derive(serde::Deserialize)]
    struct Player {
        position: (i64, i64),
        orientation: (i64, i64),
        held_object: Option<Obj>,
    }
    #[derive(serde::Deserialize)]
    struct St {
        players: Vec<Player>,
        objects: Vec<Obj>,
    }
    let s: St = serde_json::from_value(state.clone()).map_err(|e| e.to_string())?;
    Ok(Frame {
        chefs: s
            .players
            .iter()
            .map(|p| Chef {
                position: p.position,
                orientation: p.orientation,
                held: match &p.held_object {
                    None => Held::Nothing,
                    Some(o) if o.name == "onion" => Held::Onion,
                    Some(_) => Held::Other,
                },
            })
            .collect(),
        onions: s
            .objects
            .iter()
            .filter(|o| o.name == "onion")
            .map(|o| o.position)
            .collect(),
    })
}

fn participant(
    r: &StudyRecord,
    dir: &Path,
    rounds: u32,
    problems: &mut Vec<String>,
) -> ParticipantMeasures {
    let mut training = Vec::new();
    let mut decisions = Vec::new();
    let mut evaluation = None;
    for g in &r.games {
        if !matches!(g.outcome, Some(GameOutcome::Finished(_))) {
            continue;
        }
        let number = match g.slot {
            Slot::Tutorial => continue,
            Slot::Training { game, round } => (game - 1) * rounds + round,
            Slot::Evaluation { game } => game,
        };
        let m = match game_measure(&dir.join(&g.log), g.human, number) {
            Ok(Some(m)) => m,
            Ok(None) => continue,
            Err(e) => {
                problems.push(format!("participants/{}/{}: {e}", r.participant, g.log));
                continue;
            }
        };
        match g.slot {
            Slot::Training { .. } => {
                if let Some(d) = &g.decision {
                    decisions.push(DecisionMeasure {
                        round: number,
                        role: g.roles.get(g.human).cloned().unwrap_or_default(),
                        p: d.p
                            .iter()
                            .enumerate()
                            .map(|(i, p)| {
                                (
                                    SKILLS.get(i).map_or(format!("skill{i}"), |s| s.to_string()),
                                    *p,
                                )
                            })
                            .collect(),
                    });
                }
                training.push(m);
            }
            _ => evaluation = Some(m),
        }
    }
    let ended_early = r.completion.as_ref().is_some_and(|c| c.fallback.is_some());
    let excluded = if r.skipped_games() > 0 {
        Some("flagged: skipped a game".to_string())
    } else if ended_early {
        Some("the waiting room ended the study".to_string())
    } else if evaluation.is_none() {
        Some("no complete evaluation game".to_string())
    } else {
        None
    };
    ParticipantMeasures {
        participant: r.participant.to_string(),
        condition: r
            .condition
            .as_ref()
            .map(|a| a.condition.clone())
            .unwrap_or_default(),
        excluded,
        training,
        evaluation,
        decisions,
    }
}

impl Results {
    /// `measures.csv`: one row per completed participant.
    pub fn measures_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        for m in &self.measures {
            let scores: Vec<f64> = m.training.iter().map(|g| g.score).collect();
            let row = MeasureRow {
                participant: &m.participant,
                condition: &m.condition,
                included: m.excluded.is_none(),
                excluded_because: m.excluded.as_deref().unwrap_or(""),
                training_games: m.training.len(),
                training_mean_score: (!scores.is_empty()).then(|| analysis::stats::mean(&scores)),
                found_in_training: m.found_in_training(),
                training_human_share: m.training_share(),
                evaluation_score: m.evaluation.as_ref().map(|g| g.score),
                used_in_evaluation: m.evaluation.as_ref().map(|g| g.strategy),
                evaluation_human_share: m.evaluation.as_ref().map(|g| g.human_share),
            };
            // Serialising plain numbers, strings and booleans into memory cannot fail.
            let _ = w.serialize(row);
        }
        if self.measures.is_empty() {
            let _ = w.write_record([
                "participant",
                "condition",
                "included",
                "excluded_because",
                "training_games",
                "training_mean_score",
                "found_in_training",
                "training_human_share",
                "evaluation_score",
                "used_in_evaluation",
                "evaluation_human_share",
            ]);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// The three files.
    pub fn files(&self) -> Files {
        Files {
            json: serde_json::to_string_pretty(&self.report).unwrap_or_default() + "\n",
            csv: self.measures_csv(),
            html: html(&self.report, &self.problems),
        }
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "–".into(),
    }
}

fn ci(c: Option<[f64; 2]>) -> String {
    match c {
        Some([lo, hi]) => format!("[{lo:.1}, {hi:.1}]"),
        None => "–".into(),
    }
}

fn pct(x: f64) -> String {
    format!("{:.0}%", 100.0 * x)
}

/// The figures of the report: training scores, the strategy found so far, the teacher's P.
fn figures(report: &Report) -> String {
    let games: u32 = report
        .conditions
        .iter()
        .flat_map(|c| c.training.iter().map(|g| g.game))
        .max()
        .unwrap_or(0);
    let scores = plot::Panel {
        title: "Training score by game".into(),
        marker: None,
        series: report
            .conditions
            .iter()
            .map(|c| plot::Series {
                name: c.name.clone(),
                ys: (1..=games)
                    .map(|g| {
                        c.training
                            .iter()
                            .find(|t| t.game == g)
                            .map_or(f64::NAN, |t| t.mean)
                    })
                    .collect(),
            })
            .collect(),
    };
    let p = |skill: &str| plot::Panel {
        title: format!("Teacher's E[P] {skill}"),
        marker: None,
        series: report
            .conditions
            .iter()
            .filter(|c| c.teacher.iter().any(|r| r.p.contains_key(skill)))
            .map(|c| plot::Series {
                name: c.name.clone(),
                ys: c
                    .teacher
                    .iter()
                    .map(|r| r.p.get(skill).copied().unwrap_or(f64::NAN))
                    .collect(),
            })
            .collect(),
    };
    let fig = plot::Figure {
        title: format!("{}: training", report.study),
        x_label: "training game - 1".into(),
        y_label: "mean".into(),
        marker_label: String::new(),
        panels: vec![scores, p(SKILLS[0]), p(SKILLS[1])],
    };
    plot::to_svg(&plot::layout(&fig))
}

/// `report.html`: self-contained (styles and figures inline, nothing fetched).
pub fn html(report: &Report, problems: &[String]) -> String {
    let mut h = String::new();
    let title = format!("{}: results", esc(&report.study));
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title>\n\
         <style>body{{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;color:#111}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:4px 8px;text-align:right}}\
         th:first-child,td:first-child{{text-align:left}}.bar{{position:relative;height:14px;width:240px;background:#eee}}\
         .bar span{{position:absolute;top:0;height:14px;background:#1f77b4}}.bar i{{position:absolute;top:6px;height:2px;background:#000}}\
         svg{{max-width:100%;height:auto}}</style></head><body>\n<h1>{title}</h1>\n"
    );
    let _ = writeln!(
        h,
        "<p>{} completed participants, {} excluded (flagged, ended early, or no complete evaluation). \
         Scores are the team's points (20 a soup).</p>",
        report.participants, report.excluded
    );
    let top = report
        .conditions
        .iter()
        .filter_map(|c| c.evaluation.ci95.map(|x| x[1]).or(Some(c.evaluation.mean)))
        .fold(1.0f64, f64::max);
    h.push_str(
        "<h2>Evaluation with the unseen partner</h2>\n<table><tr><th>condition</th><th>n</th>\
         <th>mean</th><th>sd</th><th>95% CI</th><th></th><th>found the strategy in training</th>\
         <th>used it in the evaluation</th><th>human share, training</th><th>human share, evaluation</th></tr>\n",
    );
    for c in &report.conditions {
        let e = &c.evaluation;
        let w = |x: f64| (x.max(0.0) / top * 100.0).clamp(0.0, 100.0);
        let bar = match e.ci95 {
            Some([lo, hi]) => format!(
                "<div class=\"bar\"><span style=\"left:0;width:{:.1}%\"></span><i style=\"left:{:.1}%;width:{:.1}%\"></i></div>",
                w(e.mean),
                w(lo),
                (w(hi) - w(lo)).max(0.5)
            ),
            None => format!(
                "<div class=\"bar\"><span style=\"left:0;width:{:.1}%\"></span></div>",
                w(e.mean)
            ),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{bar}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&c.name),
            c.n,
            e.mean,
            num(e.sd, 1),
            ci(e.ci95),
            pct(c.strategy.found_in_training),
            pct(c.strategy.used_in_evaluation),
            pct(c.human_share.training),
            pct(c.human_share.evaluation)
        );
    }
    h.push_str("</table>\n<h2>Tests (one-sided, on the evaluation score)</h2>\n<table><tr><th>a &gt; b</th><th>test</th><th>statistic</th><th>df</th><th>p</th></tr>\n");
    for t in &report.tests {
        let _ = writeln!(
            h,
            "<tr><td>{} &gt; {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&t.a),
            esc(&t.b),
            esc(&t.test),
            num(t.statistic, 3),
            num(t.df, 1),
            num(t.p, 4)
        );
    }
    h.push_str("</table>\n<table><tr><th>a vs b</th><th>Hedges' g</th><th>n per condition for 80% power (α = 0.05, one-sided)</th></tr>\n");
    for e in &report.effects {
        let _ = writeln!(
            h,
            "<tr><td>{} vs {}</td><td>{}</td><td>{}</td></tr>",
            esc(&e.a),
            esc(&e.b),
            num(e.hedges_g, 2),
            e.n_per_condition_for_80pct_power
                .map_or("– (no effect in this direction)".into(), |n| n
                    .to_string())
        );
    }
    h.push_str("</table>\n<h2>Training</h2>\n<table><tr><th>condition</th>");
    let games: Vec<u32> = report
        .conditions
        .first()
        .map(|c| c.training.iter().map(|g| g.game).collect())
        .unwrap_or_default();
    for g in &games {
        let _ = write!(h, "<th>game {g}</th>");
    }
    h.push_str("</tr>\n");
    for c in &report.conditions {
        let _ = write!(h, "<tr><td>{}</td>", esc(&c.name));
        for g in &games {
            match c.training.iter().find(|t| t.game == *g) {
                Some(t) => {
                    let _ = write!(h, "<td>{:.1} {}</td>", t.mean, ci(t.ci95));
                }
                None => h.push_str("<td>–</td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n<h2>The teacher's choices by round</h2>\n<table><tr><th>condition</th><th>round</th><th>roles</th><th>E[P] ingredients</th><th>E[P] delivery</th></tr>\n");
    for c in &report.conditions {
        for r in &c.teacher {
            let roles: Vec<String> = r
                .roles
                .iter()
                .map(|(k, v)| format!("{} {v}", esc(k)))
                .collect();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&c.name),
                r.round,
                roles.join(", "),
                num(r.p.get(SKILLS[0]).copied(), 2),
                num(r.p.get(SKILLS[1]).copied(), 2)
            );
        }
    }
    h.push_str("</table>\n<h2>Figures</h2>\n");
    h.push_str(&figures(report));
    if !problems.is_empty() {
        h.push_str("\n<h2>Files not used</h2>\n<ul>\n");
        for p in problems {
            let _ = writeln!(h, "<li>{}</li>", esc(p));
        }
        h.push_str("</ul>\n");
    }
    h.push_str(
        "\n<p>Definitions: docs/running-a-study.md, \"Read the result\".</p>\n</body></html>\n",
    );
    h
}
