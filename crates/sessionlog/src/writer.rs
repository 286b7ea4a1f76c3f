//! Writing logs: one line per record, flushed at once, never rewritten.
//!
//! Each call serializes the whole record first and hands it to the sink in one `write_all` followed by
//! `flush`, so a crash loses at most the line being written; the reader treats such a cut-off last line
//! as "incomplete". [`Recorder`] sits on top for game loops: it turns each kitchen step into a
//! [`StepRecord`], adds the state when due, keeps the totals, and writes the end record.

use crate::record::{EndRecord, Header, Map, NoteRecord, StepRecord, Tally};
use crate::EndReason;
use kitchen::{Action, Kitchen, State, StepInfo};
use serde::Serialize;
use std::io::{self, Write};

/// A record with its `type` tag, serialized without copying the body.
#[derive(Serialize)]
struct Tagged<'a, T: Serialize> {
    #[serde(rename = "type")]
    kind: &'static str,
    #[serde(flatten)]
    body: &'a T,
}

/// A record body with a typed `extra` after its own fields (whose `extra` map is then empty).
#[derive(Serialize)]
struct WithExtra<'a, T: Serialize, E: Serialize> {
    #[serde(flatten)]
    record: &'a T,
    #[serde(skip_serializing_if = "Option::is_none")]
    extra: Option<&'a E>,
}

/// Appends records to a sink, one JSON line each, flushing after every line.
#[derive(Debug)]
pub struct Writer<W: Write> {
    out: W,
    ended: bool,
    /// The line being written, reused so that writing a record allocates nothing once warm.
    line: Vec<u8>,
}

impl<W: Write> Writer<W> {
    /// Starts a log: writes the header line.
    pub fn new(out: W, header: &Header) -> io::Result<Writer<W>> {
        let mut w = Writer {
            out,
            ended: false,
            line: Vec::new(),
        };
        w.line("header", header)?;
        Ok(w)
    }

    /// Appends a step record.
    pub fn step(&mut self, r: &StepRecord) -> io::Result<()> {
        self.line("step", r)
    }

    /// Appends a step record whose `extra` is `extra` (typed, e.g. [`crate::StepExtra`]; `r.extra`
    /// must then be empty, `None` writes no `extra`).
    pub fn step_with<S: Serialize, E: Serialize>(
        &mut self,
        r: &StepRecord<S>,
        extra: Option<&E>,
    ) -> io::Result<()> {
        self.line("step", &WithExtra { record: r, extra })
    }

    /// Appends a note.
    pub fn note(&mut self, r: &NoteRecord) -> io::Result<()> {
        self.line("note", r)
    }

    /// Appends the end record; nothing may follow it.
    pub fn end(&mut self, r: &EndRecord) -> io::Result<()> {
        self.line("end", r)?;
        self.ended = true;
        Ok(())
    }

    /// The sink back.
    pub fn into_inner(self) -> W {
        self.out
    }

    fn line<T: Serialize>(&mut self, kind: &'static str, body: &T) -> io::Result<()> {
        if self.ended {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("session log: cannot write a {kind} record after the end record"),
            ));
        }
        self.line.clear();
        serde_json::to_writer(&mut self.line, &Tagged { kind, body }).map_err(io::Error::other)?;
        self.line.push(b'\n');
        self.out.write_all(&self.line)?;
        self.out.flush()
    }
}

/// Records a game as it is played: feed it every kitchen step, then [`Recorder::finish`].
#[derive(Debug)]
pub struct Recorder<W: Write> {
    writer: Writer<W>,
    state_every: u32,
    horizon: u32,
    tally: Tally,
    /// The step being written, reused so a step allocates nothing once warm.
    step: StepRecord,
}

impl<W: Write> Recorder<W> {
    /// Writes the header and gets ready for step 0.
    pub fn new(out: W, header: &Header) -> io::Result<Recorder<W>> {
        Ok(Recorder {
            writer: Writer::new(out, header)?,
            state_every: header.state_every,
            horizon: header.horizon,
            tally: Tally::new(header.agents.len()),
            step: StepRecord::from_step(0, &[], &StepInfo::default(), None),
        })
    }

    /// The index the next step will get (= steps recorded so far).
    pub fn next_t(&self) -> u32 {
        self.tally.steps
    }

    /// The totals so far.
    pub fn tally(&self) -> &Tally {
        &self.tally
    }

    /// Records one step: `joint` was applied and produced `info` and the state `after`.
    pub fn step(
        &mut self,
        kitchen: &Kitchen,
        joint: &[Action],
        info: &StepInfo,
        after: &State,
    ) -> io::Result<()> {
        self.step_with_extra(kitchen, joint, info, after, Map::new())
    }

    /// Like [`Recorder::step`], with free-form `extra` fields (timestamps, sequence numbers...).
    pub fn step_with_extra(
        &mut self,
        kitchen: &Kitchen,
        joint: &[Action],
        info: &StepInfo,
        after: &State,
        extra: Map,
    ) -> io::Result<()> {
        self.step_with_state(joint, info, || kitchen.state_to_json(after), extra)
    }

    /// Like [`Recorder::step_with_extra`] for a caller that has the state's JSON already (the
    /// server sends it to the browser): `state` is called only when the format keeps this step's state.
    pub fn step_with_state(
        &mut self,
        joint: &[Action],
        info: &StepInfo,
        state: impl FnOnce() -> serde_json::Value,
        extra: Map,
    ) -> io::Result<()> {
        self.fill(joint, info, state);
        self.step.extra = extra;
        let written = self.writer.step(&self.step);
        self.step.extra = Map::new();
        self.done(written)
    }

    /// Like [`Recorder::step_with_state`] with a typed `extra` (the server's [`crate::StepExtra`];
    /// `None` writes none), serialized straight into the line without a JSON map, and the state in
    /// any form that serializes to its `to_dict` JSON (the server's `StateView`: no value built).
    pub fn step_typed<S: Serialize, E: Serialize>(
        &mut self,
        joint: &[Action],
        info: &StepInfo,
        state: impl FnOnce() -> S,
        extra: Option<&E>,
    ) -> io::Result<()> {
        let t = self.tally.steps;
        let due = crate::record::state_due(t, self.state_every, self.horizon);
        self.step.refill(t, joint, info, None);
        // The reused record's vectors lent to a record of the caller's state form, and given back.
        let step = &mut self.step;
        let line = StepRecord {
            t,
            joint_action: std::mem::take(&mut step.joint_action),
            sparse_r_by_agent: std::mem::take(&mut step.sparse_r_by_agent),
            shaped_r_by_agent: std::mem::take(&mut step.shaped_r_by_agent),
            events_by_agent: std::mem::take(&mut step.events_by_agent),
            state: due.then(state),
            extra: std::mem::take(&mut step.extra),
        };
        let written = self.writer.step_with(&line, extra);
        let step = &mut self.step;
        step.joint_action = line.joint_action;
        step.sparse_r_by_agent = line.sparse_r_by_agent;
        step.shaped_r_by_agent = line.shaped_r_by_agent;
        step.events_by_agent = line.events_by_agent;
        step.extra = line.extra;
        self.done(written)
    }

    /// Fills the reused step record with step `t`'s facts (the one conversion is
    /// [`StepRecord::from_step`]'s; this is the same without allocating).
    fn fill(
        &mut self,
        joint: &[Action],
        info: &StepInfo,
        state: impl FnOnce() -> serde_json::Value,
    ) {
        let t = self.tally.steps;
        let due = crate::record::state_due(t, self.state_every, self.horizon);
        self.step.refill(t, joint, info, due.then(state));
    }

    /// Counts the step if it was written.
    fn done(&mut self, written: io::Result<()>) -> io::Result<()> {
        let r = written.map(|()| self.tally.add(&self.step));
        self.step.state = None;
        r
    }

    /// Writes a note with a typed `extra` (the server's [`crate::NoteExtra`]; `None` writes none).
    pub fn note_typed<E: Serialize>(
        &mut self,
        kind: &str,
        message: Option<String>,
        extra: Option<&E>,
    ) -> io::Result<()> {
        let r = NoteRecord {
            t: self.tally.steps,
            kind: kind.to_string(),
            message,
            extra: Map::new(),
        };
        self.writer.line("note", &WithExtra { record: &r, extra })
    }

    /// Writes a note at the current step count.
    pub fn note(&mut self, kind: &str, message: Option<String>, extra: Map) -> io::Result<()> {
        let r = NoteRecord {
            t: self.tally.steps,
            kind: kind.to_string(),
            message,
            extra,
        };
        self.writer.note(&r)
    }

    /// The sink back, without writing an end record (the log stays open-ended).
    pub fn into_inner(self) -> W {
        self.writer.into_inner()
    }

    /// Writes the end record with the totals and `reason`; returns the sink and the record.
    pub fn finish(self, reason: EndReason) -> io::Result<(W, EndRecord)> {
        self.finish_with_extra(reason, Map::new())
    }

    /// Like [`Recorder::finish`], with a typed `extra` (the server's [`crate::EndExtra`]).
    pub fn finish_typed<E: Serialize>(
        mut self,
        reason: EndReason,
        extra: Option<&E>,
    ) -> io::Result<(W, EndRecord)> {
        let end = self.tally.end(reason);
        self.writer.line(
            "end",
            &WithExtra {
                record: &end,
                extra,
            },
        )?;
        self.writer.ended = true;
        Ok((self.writer.into_inner(), end))
    }

    /// Like [`Recorder::finish`], with free-form `extra` fields on the end record.
    pub fn finish_with_extra(
        mut self,
        reason: EndReason,
        extra: Map,
    ) -> io::Result<(W, EndRecord)> {
        let mut end = self.tally.end(reason);
        end.extra = extra;
        self.writer.end(&end)?;
        Ok((self.writer.into_inner(), end))
    }
}
