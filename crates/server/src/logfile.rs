//! A game's session log on disk: `<data>/games/<game_id>.jsonl`, in the sessionlog format.
//!
//! The file is created with `create_new` under a server-made id, so no request can name or overwrite a
//! path. Records go through `sessionlog::Recorder` (the one log writer, shared with `coach play`)
//! straight into an unbuffered `File`: each record is one `write` of a whole line, so a crash or
//! `kill -9` loses at most the line being written, and the reader already treats such a cut-off last
//! line as incomplete rather than corrupt. A log whose header cannot be written (a full disk) is
//! removed again, so a refused game leaves no file. This module adds only that file handling and the
//! server's facts in the header's `meta`.

use crate::spec::GameSpec;
use kitchen::{Action, State, StepInfo};
use serde_json::{json, Value};
use sessionlog::{EndReason, Header, Map, Recorder};
use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

/// The open log of one game.
pub struct GameLog {
    recorder: Option<Recorder<File>>,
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
        let mut header = Header::for_game(
            &spec.kitchen,
            Some(seed),
            spec.agent_names(),
            spec.horizon,
            spec.state_every,
            start,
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
            ("human", json!(spec.humans.first().copied().unwrap_or(0))),
            ("humans", json!(spec.humans)),
            ("reconnect_grace_ms", json!(spec.grace.as_millis() as u64)),
            ("created_ms", json!(crate::protocol::now_ms())),
        ] {
            header.meta.insert(k.into(), v);
        }
        match Recorder::new(file, &header) {
            Ok(r) => Ok(GameLog {
                recorder: Some(r),
                path,
            }),
            Err(e) => {
                // No header, no log: a full disk must not leave an empty file that replay calls corrupt.
                let _ = std::fs::remove_file(&path);
                Err(e)
            }
        }
    }

    /// Where the log is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn recorder(&mut self) -> io::Result<&mut Recorder<File>> {
        self.recorder.as_mut().ok_or_else(ended)
    }

    /// Appends the next step; `state` (the state after it) is kept only when the format says it is due.
    pub fn step(
        &mut self,
        joint: &[Action],
        info: &StepInfo,
        state: Value,
        extra: Map,
    ) -> io::Result<()> {
        self.recorder()?
            .step_with_state(joint, info, move || state, extra)
    }

    /// Appends a note at the current step count.
    pub fn note(&mut self, kind: &str, message: Option<String>, extra: Value) -> io::Result<()> {
        self.recorder()?.note(kind, message, into_map(extra))
    }

    /// Appends the end record with the totals; nothing may follow it.
    pub fn end(&mut self, reason: EndReason, extra: Value) -> io::Result<()> {
        let rec = self.recorder.take().ok_or_else(ended)?;
        rec.finish_with_extra(reason, into_map(extra)).map(|_| ())
    }
}

/// Writing after the end record.
fn ended() -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, "the log has its end record")
}

fn into_map(v: Value) -> Map {
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}
