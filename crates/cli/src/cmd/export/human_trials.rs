//! `coach export --to human-trials-csv DATA OUT.csv`: every game in DATA as the reference's raw
//! human-trials CSV (docs/session-log.md, "Export"), the schema the field's BC partners train on.
//!
//! DATA is a study's data directory (`participants/<id>/*.jsonl`), a directory of session logs
//! (`coach play --episodes N`) or one log. Each log is verified by replay and its states come from
//! the replay; a log that does not replay stops the export, naming the file. One game is one trial:
//! - `trial_id` is the log's path under DATA without `.jsonl` (`p7/eval.0`, `episode-0003`);
//! - `player_i_is_human` is whether the header's `agents[i]` is `human`; a person's id is the
//!   participant: `meta.participants[i]` (a game several people played), else the study
//!   directory's name, else the header's `meta.participant`, else `human`;
//!   a robot's id its agent name (`greedy`, `onnx:bc.onnx`);
//! - `state` is s_t, the state the joint action was chosen in; `reward` that step's sparse sum and
//!   `score` the sum so far (this step included), `cur_gameloop` is t;
//! - `time_elapsed` is seconds from the game's `start` note to the step's `wall_ms` (server logs),
//!   else (t + 1) ticks of `meta.tick_ms` (150 ms, the server's default, when the log has none, as
//!   bot runs have no clock); `time_left` is the horizon's duration minus that, rounded to whole
//!   seconds, as the 2019 files have it.
//!
//! The same log linked into two participants' directories (a game two people played) is exported
//! once, found by its header's `meta.game_id` and `meta.created_ms`.

use super::{replay, Replayed};
use anyhow::{bail, Context};
use sessionlog::record::Map;
use sessionlog::{NoteExtra, StepExtra};
use std::collections::HashSet;
use std::path::Path;
use trajectories::{human_trials_to_csv, joint_action_value, layout_cell, HumanGame, HumanStep};

/// The tick assumed for logs that record none (the server's default `tick_ms`).
const DEFAULT_TICK_MS: f64 = 150.0;

/// Runs the export.
pub fn run(data: &Path, out: &Path) -> anyhow::Result<()> {
    let files = if data.is_dir() {
        super::super::train_bc::data_files(data, &["jsonl"])?
    } else if data.is_file() {
        vec![(data.to_path_buf(), study::store::participant_of(data))]
    } else {
        bail!("{}: no such file or directory", data.display());
    };
    if files.is_empty() {
        bail!("{}: no session logs (.jsonl) found", data.display());
    }
    let mut seen = HashSet::new();
    let mut games = Vec::new();
    let (mut rows, mut incomplete) = (0, 0);
    for (f, participant) in &files {
        let r = replay(f)?;
        let meta = &r.log.header.meta;
        if let (Some(id), Some(created)) = (meta.get("game_id"), meta.get("created_ms")) {
            if !seen.insert(format!("{id}/{created}")) {
                continue;
            }
        }
        if !r.summary.complete() {
            incomplete += 1;
            eprintln!(
                "warning: {} is incomplete; exported the {} steps it has",
                f.display(),
                r.log.steps.len()
            );
        }
        let trial = f
            .strip_prefix(data)
            .ok()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(f.as_path())
            .with_extension("");
        let participant = participant.as_ref().map(|p| p.as_str());
        let game = to_game(&r, &trial.display().to_string(), participant)
            .with_context(|| f.display().to_string())?;
        rows += game.steps.len();
        games.push(game);
    }
    let text = human_trials_to_csv(&games)?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "exported {} games, {rows} steps to {}{}",
        games.len(),
        out.display(),
        if incomplete > 0 {
            format!(" ({incomplete} incomplete)")
        } else {
            String::new()
        }
    );
    Ok(())
}

fn number(meta: &Map, key: &str) -> Option<f64> {
    meta.get(key).and_then(|v| v.as_f64())
}

/// One replayed log as one trial.
fn to_game(r: &Replayed, trial_id: &str, participant: Option<&str>) -> anyhow::Result<HumanGame> {
    let h = &r.log.header;
    if h.agents.len() != 2 {
        bail!(
            "the game has {} players; the human-trials schema has two (player_0, player_1)",
            h.agents.len()
        );
    }
    // A game several people played names them per seat (`meta.participants`); otherwise the one
    // person is the study directory's participant, or `meta.participant`.
    let per_seat = |i: usize| h.participant_at(i).map(str::to_string);
    let person = participant
        .map(str::to_string)
        .or_else(|| {
            h.meta
                .get("participant")
                .and_then(|v| v.as_str())
                .map(str::to_string)
        })
        .unwrap_or_else(|| "human".into());
    let is_human = [h.agents[0] == "human", h.agents[1] == "human"];
    let ids = [0, 1].map(|i| match (is_human[i], per_seat(i)) {
        (true, Some(id)) => id,
        (true, None) => person.clone(),
        (false, _) => h.agents[i].clone(),
    });
    let tick_s = number(&h.meta, "tick_ms").unwrap_or(DEFAULT_TICK_MS) / 1000.0;
    let start_ms = r
        .log
        .notes
        .iter()
        .find(|n| n.kind == "start")
        .map(|n| NoteExtra::of(&n.extra).context("the start note's extra"))
        .transpose()?
        .and_then(|e| e.wall_ms);
    let total_s = h.horizon as f64 * tick_s;
    let mut score = 0.0;
    let steps = r
        .log
        .steps
        .iter()
        .enumerate()
        .map(|(t, rec)| {
            let reward: f64 = rec.sparse_r_by_agent.iter().sum();
            score += reward;
            let wall_ms = StepExtra::of(&rec.extra)
                .with_context(|| format!("step {t}: extra"))?
                .wall_ms;
            let elapsed = match (start_ms, wall_ms) {
                (Some(start), Some(wall)) => (wall - start) / 1000.0,
                _ => (t + 1) as f64 * tick_s,
            };
            Ok(HumanStep {
                row: 0,
                state: r.kitchen.state_to_json(&r.states[t]),
                joint_action: joint_action_value(&rec.joint_action),
                reward,
                time_left: (total_s - elapsed).round(),
                score,
                time_elapsed: (elapsed * 1000.0).round() / 1000.0,
                cur_gameloop: t as i64,
                player_ids: ids.clone(),
                player_is_human: is_human,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(HumanGame {
        trial_id: trial_id.to_string(),
        layout_name: h.layout.name.clone(),
        layout: layout_cell(r.kitchen.layout()),
        steps,
    })
}
