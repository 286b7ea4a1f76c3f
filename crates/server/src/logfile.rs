//! A game's session log on disk: `<data>/games/<game_id>.jsonl`, in the sessionlog format.
//!
//! The file is created with `create_new` under a server-made id, so no request can name or overwrite a
//! path. Records go through `sessionlog::Recorder` (the one log writer, shared with `coach play`),
//! serialized on the tick into the game's buffer and written by the log-writer thread
//! ([`crate::log_writer`]): `kill -9` loses at most the last tick's lines, and the reader already
//! treats a cut-off last line as incomplete rather than corrupt. The header and the end record are
//! written at once. A log whose header cannot be written (a full disk) is removed again, so a refused
//! game leaves no file. This module adds only that file handling, the server's facts in the header's
//! `meta`, and the typed `extra`s (`sessionlog::StepExtra`, `NoteExtra`, `EndExtra`).

use crate::log_writer::{Pending, Sink};
use crate::spec::GameSpec;
use kitchen::{Action, State, StepInfo};
use serde_json::json;
use sessionlog::{EndExtra, EndReason, Header, NoteExtra, Recorder, StepExtra};
use std::fs::OpenOptions;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The open log of one game.
pub struct GameLog {
    recorder: Option<Recorder<Sink>>,
    pending: Arc<Pending>,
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
        let pending = Pending::new(file);
        match Recorder::new(Sink(Arc::clone(&pending)), &header)
            .and_then(|r| pending.write_now().map(|()| r))
        {
            Ok(r) => Ok(GameLog {
                recorder: Some(r),
                pending,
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

    fn recorder(&mut self) -> io::Result<&mut Recorder<Sink>> {
        self.recorder.as_mut().ok_or_else(ended)
    }

    /// Called as a tick starts: writes the previous tick's lines if the writer thread has not, and
    /// returns the error of a failed write. So at most one tick of lines is ever unwritten.
    pub fn catch_up(&mut self) -> io::Result<()> {
        self.pending.catch_up()
    }

    /// Appends the next step; `state` (the state after it) is serialized only when the format says
    /// it is due. The line goes to the writer thread.
    pub fn step<S: serde::Serialize>(
        &mut self,
        joint: &[Action],
        info: &StepInfo,
        state: impl FnOnce() -> S,
        extra: &StepExtra,
    ) -> io::Result<()> {
        let extra = (!extra.is_empty()).then_some(extra);
        self.recorder()?.step_typed(joint, info, state, extra)?;
        self.pending.submit();
        Ok(())
    }

    /// Appends a note at the current step count (to the writer thread).
    pub fn note(
        &mut self,
        kind: &str,
        message: Option<String>,
        extra: &NoteExtra,
    ) -> io::Result<()> {
        let extra = (*extra != NoteExtra::default()).then_some(extra);
        self.recorder()?.note_typed(kind, message, extra)?;
        self.pending.submit();
        Ok(())
    }

    /// Appends the end record with the totals and writes everything now; nothing may follow it.
    pub fn end(&mut self, reason: EndReason, extra: &EndExtra) -> io::Result<()> {
        let rec = self.recorder.take().ok_or_else(ended)?;
        rec.finish_typed(reason, Some(extra))?;
        self.pending.write_now()
    }
}

/// Writing after the end record.
fn ended() -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, "the log has its end record")
}
