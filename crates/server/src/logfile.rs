//! A game's session log on disk: `<data>/games/<game_id>.jsonl`, in the sessionlog format.
//!
//! The file is created with `create_new` under a server-made id, so no request can name or overwrite a
//! path. Records go through `sessionlog::Writer` straight into an unbuffered `File`: each record is one
//! `write` of a whole line, so a crash or `kill -9` loses at most the line being written, and the
//! reader already treats such a cut-off last line as incomplete rather than corrupt. A log whose
//! header cannot be written (a full disk) is removed again, so a refused game leaves no file.

use crate::spec::GameSpec;
use kitchen::{Action, State, StepInfo};
use serde_json::{json, Value};
use sessionlog::{Dynamics, Header, LayoutSource, Map, NoteRecord, StepRecord, Tally, Writer};
use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

/// The open log of one game, with the running totals its end record needs.
pub struct GameLog {
    writer: Writer<File>,
    tally: Tally,
    header: Header,
    path: PathBuf,
}

impl GameLog {
    /// Creates the file and writes the header.
    pub fn create(
        dir: &Path,
        id: &str,
        spec: &GameSpec,
        seed: u64,
        start: &State,
    ) -> io::Result<GameLog> {
        let path = dir.join(format!("{id}.jsonl"));
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)?;
        let layout = spec.kitchen.layout();
        let mut header = Header::new(
            LayoutSource {
                name: layout.name.clone(),
                source: layout.source.clone(),
            },
            if layout.old_dynamics {
                Dynamics::Old
            } else {
                Dynamics::New
            },
            Some(seed),
            spec.agent_names(),
            spec.horizon,
            spec.state_every,
            spec.kitchen.state_to_json(start),
        );
        header.meta = spec.meta.clone();
        for (k, v) in [
            ("game_id", json!(id)),
            (
                "server",
                json!(concat!("coach-server ", env!("CARGO_PKG_VERSION"))),
            ),
            ("protocol", json!(crate::protocol::VERSION)),
            (
                "tick_ms",
                kitchen::number_to_json(spec.tick.as_secs_f64() * 1000.0),
            ),
            ("human", json!(spec.human)),
            ("reconnect_grace_ms", json!(spec.grace.as_millis() as u64)),
            ("created_ms", json!(crate::protocol::now_ms())),
        ] {
            header.meta.insert(k.into(), v);
        }
        let writer = match Writer::new(file, &header) {
            Ok(w) => w,
            Err(e) => {
                // No header, no log: a full disk must not leave an empty file that replay calls corrupt.
                let _ = std::fs::remove_file(&path);
                return Err(e);
            }
        };
        Ok(GameLog {
            writer,
            tally: Tally::new(header.agents.len()),
            header,
            path,
        })
    }

    /// Where the log is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends step `t`; `state` (the state after it) is kept only when the format says it is due.
    pub fn step(
        &mut self,
        t: u32,
        joint: &[Action],
        info: &StepInfo,
        state: Value,
        extra: Map,
    ) -> io::Result<()> {
        let due = self.header.state_due(t);
        let mut r = StepRecord::from_step(t, joint, info, due.then_some(state));
        r.extra = extra;
        self.writer.step(&r)?;
        self.tally.add(&r);
        Ok(())
    }

    /// Appends a note at step count `t`.
    pub fn note(
        &mut self,
        t: u32,
        kind: &str,
        message: Option<String>,
        extra: Value,
    ) -> io::Result<()> {
        self.writer.note(&NoteRecord {
            t,
            kind: kind.to_string(),
            message,
            extra: into_map(extra),
        })
    }

    /// Appends the end record with the totals.
    pub fn end(&mut self, reason: &str, extra: Value) -> io::Result<()> {
        let mut end = self.tally.end(reason);
        end.extra = into_map(extra);
        self.writer.end(&end)
    }
}

fn into_map(v: Value) -> Map {
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}
