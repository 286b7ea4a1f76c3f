//! Verifying a log by playing it again.
//!
//! The header holds everything the game depended on (layout text, dynamics, start state), so the
//! recorded joint actions can be re-applied with the kitchen and every recorded reward, event, state
//! and total compared with what the replay gives. The first disagreement is reported with its step and
//! field path, e.g. `step 17: sparse_r_by_agent[0]: log has 20, replay gives 0`.

use crate::num;
use crate::reader::Log;
use crate::record::{Dynamics, Header, StepRecord, Tally};
use crate::wire::event_names;
use kitchen::{Kitchen, Layout, State, StepInfo};
use serde_json::Value;
use std::fmt;

/// Where in the log a divergence was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Place {
    /// The header (the game cannot even be set up).
    Header,
    /// The step record with this index.
    Step(u32),
    /// The end record.
    End,
}

/// What is wrong at that place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    /// The log says one thing, the replay another.
    Mismatch {
        /// The logged value, as JSON text.
        log: String,
        /// The replayed value, as JSON text.
        replay: String,
    },
    /// The logged value cannot be used at all.
    Invalid(String),
}

/// The first point where a log and its replay disagree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Divergence {
    /// Header, step or end.
    pub place: Place,
    /// Field path within the record, e.g. `state.players[0].position`.
    pub field: String,
    /// The disagreement.
    pub problem: Problem,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.place {
            Place::Header => write!(f, "header: ")?,
            Place::Step(t) => write!(f, "step {t}: ")?,
            Place::End => write!(f, "end record: ")?,
        }
        match &self.problem {
            Problem::Mismatch { log, replay } => {
                write!(f, "{}: log has {log}, replay gives {replay}", self.field)
            }
            Problem::Invalid(why) => write!(f, "{}: {why}", self.field),
        }
    }
}

impl std::error::Error for Divergence {}

/// What a successful verification found.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifySummary {
    /// Step records replayed.
    pub steps: u32,
    /// Recorded states compared.
    pub states_checked: u32,
    /// Totals over the replayed steps.
    pub tally: Tally,
    /// The end record's reason, if the log has one.
    pub end_reason: Option<crate::EndReason>,
    /// Whether the last line had been cut off.
    pub truncated: bool,
}

impl VerifySummary {
    /// Whether the log had an end record and no cut-off line.
    pub fn complete(&self) -> bool {
        self.end_reason.is_some() && !self.truncated
    }
}

fn invalid(place: Place, field: &str, why: impl fmt::Display) -> Divergence {
    Divergence {
        place,
        field: field.to_string(),
        problem: Problem::Invalid(why.to_string()),
    }
}

fn mismatch(place: Place, field: String, log: String, replay: String) -> Divergence {
    Divergence {
        place,
        field,
        problem: Problem::Mismatch { log, replay },
    }
}

/// Builds the kitchen and start state a header describes.
pub fn setup(header: &Header) -> Result<(Kitchen, State), Divergence> {
    let layout = Layout::parse("log header", &header.layout.name, &header.layout.source)
        .map_err(|e| invalid(Place::Header, "layout.source", e))?
        .with_old_dynamics(header.dynamics == Dynamics::Old)
        .map_err(|e| invalid(Place::Header, "dynamics", e))?;
    let kitchen = Kitchen::new(layout).map_err(|e| invalid(Place::Header, "layout", e))?;
    let grid = &header.layout.grid;
    if !grid.is_empty() && *grid != crate::terrain_rows(kitchen.layout()) {
        let why = "does not match the terrain of layout.source (viewers draw this grid)";
        return Err(invalid(Place::Header, "layout.grid", why));
    }
    if header.agents.len() != kitchen.num_players() {
        return Err(invalid(
            Place::Header,
            "agents",
            format!(
                "{} agents for a layout with {} players",
                header.agents.len(),
                kitchen.num_players()
            ),
        ));
    }
    let start = kitchen
        .state_from_json(&header.start_state)
        .map_err(|e| invalid(Place::Header, "start_state", e))?;
    Ok((kitchen, start))
}

/// Replays the log and checks every recorded reward, event, state and total.
pub fn verify(log: &Log) -> Result<VerifySummary, Divergence> {
    verify_with(log, |_, _| {})
}

/// Like [`verify`], also showing `visit` the start state and the state after every step.
pub fn verify_with(
    log: &Log,
    mut visit: impl FnMut(&Kitchen, &State),
) -> Result<VerifySummary, Divergence> {
    let (kitchen, mut state) = setup(&log.header)?;
    let n = kitchen.num_players();
    visit(&kitchen, &state);
    let mut tally = Tally::new(n);
    let mut info = StepInfo::default();
    let mut states_checked = 0;
    for (i, rec) in log.steps.iter().enumerate() {
        let i = i as u32;
        let at = Place::Step(i);
        if rec.t != i {
            let why = format!(
                "log has {}, expected {i} (a step record is missing, repeated or out of order)",
                rec.t
            );
            return Err(invalid(at, "t", why));
        }
        if i >= log.header.horizon {
            return Err(invalid(
                at,
                "t",
                format!("beyond the horizon {}", log.header.horizon),
            ));
        }
        if rec.joint_action.len() != n {
            let why = format!("{} actions for {n} players", rec.joint_action.len());
            return Err(invalid(at, "joint_action", why));
        }
        if rec.state.is_none() && log.header.state_due(i) {
            let why = format!("missing (state_every is {})", log.header.state_every);
            return Err(invalid(at, "state", why));
        }
        kitchen.step(&mut state, &rec.joint_action, &mut info);
        let replayed_state = rec.state.as_ref().map(|_| kitchen.state_to_json(&state));
        let replay = StepRecord::from_step(i, &rec.joint_action, &info, replayed_state);
        compare_step(rec, &replay)?;
        if rec.state.is_some() {
            states_checked += 1;
        }
        tally.add(&replay);
        visit(&kitchen, &state);
    }
    if let Some(end) = &log.end {
        let e = Place::End;
        let expect = tally.end(end.reason);
        if end.steps != expect.steps {
            let (l, r) = (end.steps.to_string(), expect.steps.to_string());
            return Err(mismatch(e, "steps".into(), l, r));
        }
        if !num::same(end.sparse_total, expect.sparse_total) {
            let (l, r) = (num::show(end.sparse_total), num::show(expect.sparse_total));
            return Err(mismatch(e, "sparse_total".into(), l, r));
        }
        compare_list(
            e.clone(),
            "sparse_by_agent",
            &end.sparse_by_agent,
            &expect.sparse_by_agent,
        )?;
        compare_list(
            e.clone(),
            "shaped_by_agent",
            &end.shaped_by_agent,
            &expect.shaped_by_agent,
        )?;
        if end.soups != expect.soups {
            let (l, r) = (end.soups.to_string(), expect.soups.to_string());
            return Err(mismatch(e, "soups".into(), l, r));
        }
    }
    Ok(VerifySummary {
        steps: log.steps.len() as u32,
        states_checked,
        tally,
        end_reason: log.end.as_ref().map(|e| e.reason),
        truncated: log.truncated.is_some(),
    })
}

fn compare_step(log: &StepRecord, replay: &StepRecord) -> Result<(), Divergence> {
    let at = Place::Step(log.t);
    compare_list(
        at.clone(),
        "sparse_r_by_agent",
        &log.sparse_r_by_agent,
        &replay.sparse_r_by_agent,
    )?;
    compare_list(
        at.clone(),
        "shaped_r_by_agent",
        &log.shaped_r_by_agent,
        &replay.shaped_r_by_agent,
    )?;
    if log.events_by_agent.len() != replay.events_by_agent.len() {
        let (l, r) = (log.events_by_agent.len(), replay.events_by_agent.len());
        let why = format!("{l} entries for {r} players");
        return Err(invalid(at, "events_by_agent", why));
    }
    for (k, (l, r)) in log
        .events_by_agent
        .iter()
        .zip(&replay.events_by_agent)
        .enumerate()
    {
        if l != r {
            let field = format!("events_by_agent[{k}]");
            return Err(mismatch(at, field, event_names(*l), event_names(*r)));
        }
    }
    if let (Some(l), Some(r)) = (&log.state, &replay.state) {
        if let Some((field, lv, rv)) = first_diff("state".to_string(), l, r) {
            return Err(mismatch(at, field, lv, rv));
        }
    }
    Ok(())
}

fn compare_list(at: Place, name: &str, log: &[f64], replay: &[f64]) -> Result<(), Divergence> {
    if log.len() != replay.len() {
        let why = format!("{} entries for {} players", log.len(), replay.len());
        return Err(invalid(at, name, why));
    }
    for (k, (l, r)) in log.iter().zip(replay).enumerate() {
        if !num::same(*l, *r) {
            return Err(mismatch(
                at,
                format!("{name}[{k}]"),
                num::show(*l),
                num::show(*r),
            ));
        }
    }
    Ok(())
}

/// The first path where two JSON values differ, with both values as short text.
fn first_diff(path: String, log: &Value, replay: &Value) -> Option<(String, String, String)> {
    match (log, replay) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, av) in a {
                let p = format!("{path}.{k}");
                match b.get(k) {
                    Some(bv) => {
                        if let Some(d) = first_diff(p, av, bv) {
                            return Some(d);
                        }
                    }
                    None => return Some((p, short(av), "nothing".into())),
                }
            }
            b.iter()
                .find(|(k, _)| !a.contains_key(*k))
                .map(|(k, bv)| (format!("{path}.{k}"), "nothing".into(), short(bv)))
        }
        // A short list of plain values (a position, an orientation) is shown whole.
        (Value::Array(a), Value::Array(b)) if a.len() <= 4 && a.iter().chain(b).all(is_plain) => {
            let same = a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| first_diff(String::new(), x, y).is_none());
            (!same).then(|| (path, short(log), short(replay)))
        }
        (Value::Array(a), Value::Array(b)) => {
            for (i, (av, bv)) in a.iter().zip(b).enumerate() {
                if let Some(d) = first_diff(format!("{path}[{i}]"), av, bv) {
                    return Some(d);
                }
            }
            (a.len() != b.len()).then(|| {
                let l = format!("{} entries", a.len());
                (format!("{path}.length"), l, format!("{} entries", b.len()))
            })
        }
        (Value::Number(a), Value::Number(b)) if a.as_f64() == b.as_f64() => None,
        (a, b) if a == b => None,
        (a, b) => Some((path, short(a), short(b))),
    }
}

fn is_plain(v: &Value) -> bool {
    !(v.is_array() || v.is_object())
}

/// Compact JSON, cut to a readable length.
fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() <= 120 {
        s
    } else {
        let cut: String = s.chars().take(117).collect();
        format!("{cut}...")
    }
}
