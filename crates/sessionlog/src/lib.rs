//! The session log: one versioned JSON-lines format for every game coach plays, bots or humans.
//!
//! A log is a header (layout text, dynamics, seed, agents, horizon, start state, free-form `meta`),
//! one record per step (joint action, rewards and events by agent, the state every `state_every`
//! steps, free-form `extra`), optional notes (disconnects, pauses) and an end record with totals.
//! The format is specified in `docs/session-log.md`.
//!
//! Layout:
//! - [`record`]: the record types, the single step-to-record conversion and the one header builder
//!   ([`Header::for_game`]); [`EndReason`] says why a game stopped; [`num`]: how numbers are spelled;
//! - [`extra`]: the server's step, note and end `extra`, typed ([`StepExtra`]), spelled once for
//!   the writer and every reader;
//! - [`input`]: each person's keys and round-trip times in a step's `extra`, one person or several;
//! - [`writer`]: [`Writer`] appends and flushes one line per record; [`Recorder`] drives it from a game loop;
//! - [`reader`]: [`read`] parses a log, naming line and field on error, tolerating a cut-off last line;
//! - [`verify`](mod@verify): [`verify()`] replays a log with the kitchen and names the first divergence.
//!
//! Everything here is pure except that the writer writes to the `W: Write` it is given.

#![warn(missing_docs)]

pub mod extra;
pub mod input;
pub mod num;
pub mod reader;
mod reason;
pub mod record;
pub mod verify;
mod wire;
pub mod writer;

pub use extra::{EndExtra, NoteExtra, RobotMiss, StepExtra};
pub use num::Num;
pub use reader::{read, Log, LogError, Truncated};
pub use reason::EndReason;
pub use record::{
    terrain_rows, Dynamics, EndRecord, Header, LayoutSource, Map, NoteRecord, Record, StepRecord,
    Tally, COACH_VERSION, FORMAT, VERSION,
};
pub use verify::{setup, verify, verify_with, Divergence, Place, Problem, VerifySummary};
pub use writer::{Recorder, Writer};
