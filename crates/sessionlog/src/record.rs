//! The record types: one JSON object per line, told apart by their `type` field.
//!
//! Field names follow the reference where it has one (`sparse_r_by_agent`, `shaped_r_by_agent`,
//! `to_dict` states) so a log reads like the reference's own data. The conversion from one kitchen step
//! to a [`StepRecord`] lives here, in [`StepRecord::from_step`], and is used both when writing and when
//! verifying, so the two can never disagree about what a record means.

use crate::{num, wire, EndReason};
use kitchen::{Action, Event, EventSet, Kitchen, Layout, State, StepInfo};
use serde::{Deserialize, Serialize};

/// The value of the header's `format` field.
pub const FORMAT: &str = "coach-session-log";

/// The schema version this crate writes and the newest it reads.
pub const VERSION: u32 = 1;

/// The coach version written into new headers.
pub const COACH_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A JSON object for free-form fields (`meta`, `extra`).
pub type Map = serde_json::Map<String, serde_json::Value>;

/// Which cooking rules the game used (kitchen-rules.md 1.5).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dynamics {
    /// Cooking starts with an empty-handed interact (the reference's default).
    New,
    /// Cooking starts by itself at three ingredients (`old_dynamics=True`).
    Old,
}

/// The layout a game was played on, embedded whole so the log replays without the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayoutSource {
    /// Layout name (as the reference knows it when it ships one of that name).
    pub name: String,
    /// The layout file's full text.
    pub source: String,
    /// The parsed terrain, one string per row ([`terrain_rows`]), so viewers need no layout parser.
    /// Absent in logs written before it was added; readers then have only `source`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grid: Vec<String>,
}

impl LayoutSource {
    /// The name, text and parsed terrain of `layout`.
    pub fn of(layout: &Layout) -> LayoutSource {
        LayoutSource {
            name: layout.name.clone(),
            source: layout.source.clone(),
            grid: terrain_rows(layout),
        }
    }
}

/// The terrain as rows of tile characters (`X O T P D S`, space), with start cells as digits `1..n`.
pub fn terrain_rows(layout: &Layout) -> Vec<String> {
    layout.grid_string().split('\n').map(String::from).collect()
}

/// The first line of every log: everything needed to replay the game.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always [`FORMAT`].
    pub format: String,
    /// Schema version ([`VERSION`] when written by this crate).
    pub version: u32,
    /// Version of the program that wrote the log.
    pub coach_version: String,
    /// The layout, name and text.
    pub layout: LayoutSource,
    /// The cooking rules in force (overrides the layout's own `old_dynamics`).
    pub dynamics: Dynamics,
    /// Seed of the game's random choices, if it had any.
    pub seed: Option<u64>,
    /// Who played each player index, e.g. `"greedy"`, `"plan:moves.json"`, `"human"`.
    pub agents: Vec<String>,
    /// Planned episode length in steps (a game may end earlier; see [`EndRecord::reason`]).
    pub horizon: u32,
    /// Steps whose record carries the state: every step `t` with `(t + 1) % state_every == 0`, and the last.
    pub state_every: u32,
    /// The state before step 0, in the reference's `to_dict` form.
    pub start_state: serde_json::Value,
    /// Free-form facts about the session (participant, condition, round, wall-clock start...).
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub meta: Map,
}

impl Header {
    /// A header with this crate's format, version and coach version, an empty `meta`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        layout: LayoutSource,
        dynamics: Dynamics,
        seed: Option<u64>,
        agents: Vec<String>,
        horizon: u32,
        state_every: u32,
        start_state: serde_json::Value,
    ) -> Header {
        Header {
            format: FORMAT.to_string(),
            version: VERSION,
            coach_version: COACH_VERSION.to_string(),
            layout,
            dynamics,
            seed,
            agents,
            horizon,
            state_every,
            start_state,
            meta: Map::new(),
        }
    }

    /// The participant at player index `seat` of a study game several people played
    /// (`meta.participants`, by player index, null for a robot).
    pub fn participant_at(&self, seat: usize) -> Option<&str> {
        self.meta.get("participants")?.get(seat)?.as_str()
    }

    /// The player index participant `id` played in a study game several people played
    /// (their index in `meta.participants`).
    pub fn seat_of_participant(&self, id: &str) -> Option<usize> {
        let seats = self.meta.get("participants")?.as_array()?;
        seats.iter().position(|p| p.as_str() == Some(id))
    }

    /// The header of a game on `kitchen` from `start`: layout (with its terrain) and dynamics from the
    /// kitchen, the rest as given. The one place a header is built from a kitchen.
    pub fn for_game(
        kitchen: &Kitchen,
        seed: Option<u64>,
        agents: Vec<String>,
        horizon: u32,
        state_every: u32,
        start: &State,
    ) -> Header {
        let layout = kitchen.layout();
        let dynamics = if layout.old_dynamics {
            Dynamics::Old
        } else {
            Dynamics::New
        };
        Header::new(
            LayoutSource::of(layout),
            dynamics,
            seed,
            agents,
            horizon,
            state_every,
            kitchen.state_to_json(start),
        )
    }

    /// Whether step `t`'s record must carry the state after it.
    pub fn state_due(&self, t: u32) -> bool {
        state_due(t, self.state_every, self.horizon)
    }
}

/// Whether step `t` must carry its state, given `state_every` (0 is read as 1) and the horizon.
pub fn state_due(t: u32, state_every: u32, horizon: u32) -> bool {
    (t + 1).is_multiple_of(state_every.max(1)) || t + 1 == horizon
}

/// One step: the joint action taken from state `t` and what it produced. `S` is the state's form:
/// a JSON value when read, or a direct writer such as `kitchen::json::view::StateView` when written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord<S = serde_json::Value> {
    /// Step index, 0-based: the action is applied to the state after `t` steps.
    pub t: u32,
    /// One action per player, `[dx, dy]` or `"interact"`.
    #[serde(with = "wire::joint")]
    pub joint_action: Vec<Action>,
    /// Delivery reward by agent.
    #[serde(with = "num::list")]
    pub sparse_r_by_agent: Vec<f64>,
    /// Shaped reward by agent.
    #[serde(with = "num::list")]
    pub shaped_r_by_agent: Vec<f64>,
    /// Event names by agent.
    #[serde(with = "wire::events")]
    pub events_by_agent: Vec<EventSet>,
    /// The state after the step (`to_dict` form), when due (see [`Header::state_every`]) or added.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<S>,
    /// Free-form facts the writer adds (server: key timestamps, sequence numbers, round-trip times).
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub extra: Map,
}

impl StepRecord {
    /// The record of step `t` from the kitchen's per-step output: the one place a step becomes a record.
    pub fn from_step(
        t: u32,
        joint: &[Action],
        info: &StepInfo,
        state: Option<serde_json::Value>,
    ) -> StepRecord {
        let n = joint.len();
        StepRecord {
            t,
            joint_action: joint.to_vec(),
            sparse_r_by_agent: info.sparse[..n].to_vec(),
            shaped_r_by_agent: info.shaped[..n].to_vec(),
            events_by_agent: info.events[..n].to_vec(),
            state,
            extra: Map::new(),
        }
    }

    /// Makes this record the one [`StepRecord::from_step`] would build, reusing its lists' buffers
    /// (`extra` is left as it is).
    pub fn refill(
        &mut self,
        t: u32,
        joint: &[Action],
        info: &StepInfo,
        state: Option<serde_json::Value>,
    ) {
        let n = joint.len();
        self.t = t;
        self.joint_action.clear();
        self.joint_action.extend_from_slice(joint);
        self.sparse_r_by_agent.clear();
        self.sparse_r_by_agent.extend_from_slice(&info.sparse[..n]);
        self.shaped_r_by_agent.clear();
        self.shaped_r_by_agent.extend_from_slice(&info.shaped[..n]);
        self.events_by_agent.clear();
        self.events_by_agent.extend_from_slice(&info.events[..n]);
        self.state = state;
    }
}

/// A remark that is not a step: disconnects, pauses, reconnects, server errors. Replay skips notes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoteRecord {
    /// Steps completed when the note was written.
    pub t: u32,
    /// What happened: `disconnect`, `reconnect`, `pause`, `resume`, `error`, `info` (others allowed).
    pub kind: String,
    /// Human-readable detail.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Free-form facts (player index, wall-clock time...).
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub extra: Map,
}

/// The last line: totals over the steps, and why the game stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EndRecord {
    /// Number of step records.
    pub steps: u32,
    /// Why the game ended.
    pub reason: EndReason,
    /// Sum of all sparse rewards (the score).
    #[serde(with = "num::scalar")]
    pub sparse_total: f64,
    /// Sparse reward summed per agent.
    #[serde(with = "num::list")]
    pub sparse_by_agent: Vec<f64>,
    /// Shaped reward summed per agent.
    #[serde(with = "num::list")]
    pub shaped_by_agent: Vec<f64>,
    /// Soups delivered (`soup_delivery` events, whatever they were worth).
    pub soups: u32,
    /// Free-form facts (server: wall-clock end time...).
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub extra: Map,
}

/// Any record, tagged by its `type` field (`header`, `step`, `note`, `end`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Record {
    /// The first line.
    Header(Header),
    /// One step.
    Step(StepRecord),
    /// A remark.
    Note(NoteRecord),
    /// The last line.
    End(EndRecord),
}

/// Running totals over step records, turned into an [`EndRecord`] at the end.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Tally {
    /// Steps counted.
    pub steps: u32,
    /// Sparse reward per agent.
    pub sparse_by_agent: Vec<f64>,
    /// Shaped reward per agent.
    pub shaped_by_agent: Vec<f64>,
    /// Soups delivered.
    pub soups: u32,
}

impl Tally {
    /// Empty totals for `n` agents.
    pub fn new(n: usize) -> Tally {
        Tally {
            steps: 0,
            sparse_by_agent: vec![0.0; n],
            shaped_by_agent: vec![0.0; n],
            soups: 0,
        }
    }

    /// Adds one step.
    pub fn add(&mut self, r: &StepRecord) {
        self.steps += 1;
        for (i, x) in r.sparse_r_by_agent.iter().enumerate() {
            if let Some(s) = self.sparse_by_agent.get_mut(i) {
                *s += x;
            }
        }
        for (i, x) in r.shaped_r_by_agent.iter().enumerate() {
            if let Some(s) = self.shaped_by_agent.get_mut(i) {
                *s += x;
            }
        }
        let delivered = r
            .events_by_agent
            .iter()
            .filter(|e| e.contains(Event::SoupDelivery))
            .count();
        self.soups += delivered as u32;
    }

    /// The sum of sparse rewards over agents.
    pub fn sparse_total(&self) -> f64 {
        self.sparse_by_agent.iter().sum()
    }

    /// The end record for these totals.
    pub fn end(&self, reason: EndReason) -> EndRecord {
        EndRecord {
            steps: self.steps,
            reason,
            sparse_total: self.sparse_total(),
            sparse_by_agent: self.sparse_by_agent.clone(),
            shaped_by_agent: self.shaped_by_agent.clone(),
            soups: self.soups,
            extra: Map::new(),
        }
    }
}
