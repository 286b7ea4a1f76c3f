//! Reading the human-trials CSV into [`HumanGame`]s, cells left as parsed JSON.

use serde_json::Value;

use super::{HumanGame, HumanStep};
use kitchen::Error;

/// Parses the human-trials CSV (header row required; extra columns such as a pandas index are
/// ignored). `state`, `joint_action`, `reward`, `trial_id` and `layout_name` are required; the other
/// listed columns default to 0 / empty / false when absent. Games come out in order of first row.
pub fn human_trials_from_csv(text: &str) -> Result<Vec<HumanGame>, Error> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let syntax = |e: csv::Error| Error::Syntax {
        what: "human-trials CSV".into(),
        message: e.to_string(),
    };
    let headers = reader.headers().map_err(syntax)?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| Error::invalid("header", format!("missing column {name:?}")))
    };
    let (c_state, c_action) = (need("state")?, need("joint_action")?);
    need("reward")?;
    let (c_trial, c_name) = (need("trial_id")?, need("layout_name")?);
    let mut games: Vec<HumanGame> = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(syntax)?;
        // The line the record starts on (the header is line 1).
        let row = rec.position().map_or(0, |p| p.line());
        let at = |column: &str, problem: String| {
            Error::invalid(format!("row {row}, column {column}"), problem)
        };
        let cell =
            |c: Option<usize>| report::unescape_cell(c.and_then(|c| rec.get(c)).unwrap_or(""));
        let number = |name: &str| -> Result<f64, Error> {
            let s = cell(col(name)).trim();
            if s.is_empty() && col(name).is_none() {
                return Ok(0.0);
            }
            s.parse::<f64>()
                .map_err(|_| at(name, format!("expected a number, got {s:?}")))
        };
        let boolean = |name: &str| -> Result<bool, Error> {
            match cell(col(name)).trim() {
                "True" | "true" | "1" | "1.0" => Ok(true),
                "False" | "false" | "0" | "0.0" | "" => Ok(false),
                s => Err(at(name, format!("expected True or False, got {s:?}"))),
            }
        };
        let state: Value = serde_json::from_str(cell(Some(c_state)))
            .map_err(|e| at("state", format!("invalid JSON: {e}")))?;
        let joint_action =
            parse_joint_action_cell(cell(Some(c_action))).map_err(|e| at("joint_action", e))?;
        let step = HumanStep {
            row,
            state,
            joint_action,
            reward: number("reward")?,
            time_left: number("time_left")?,
            score: number("score")?,
            time_elapsed: number("time_elapsed")?,
            cur_gameloop: number("cur_gameloop")? as i64,
            player_ids: [
                cell(col("player_0_id")).to_string(),
                cell(col("player_1_id")).to_string(),
            ],
            player_is_human: [boolean("player_0_is_human")?, boolean("player_1_is_human")?],
        };
        let trial = cell(Some(c_trial)).to_string();
        match games.iter_mut().find(|g| g.trial_id == trial) {
            Some(g) => g.steps.push(step),
            None => games.push(HumanGame {
                trial_id: trial,
                layout_name: cell(Some(c_name)).to_string(),
                layout: cell(col("layout")).to_string(),
                steps: vec![step],
            }),
        }
    }
    Ok(games)
}

/// A `joint_action` cell: JSON, or the demo's Python form with single quotes (`['INTERACT', [0, 1]]`).
fn parse_joint_action_cell(s: &str) -> Result<Value, String> {
    serde_json::from_str(s).or_else(|first| {
        serde_json::from_str(&s.replace('\'', "\"")).map_err(|_| format!("invalid JSON: {first}"))
    })
}
