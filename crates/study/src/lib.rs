//! The human-subject study as a product: the study file, each participant's journey through it,
//! balanced assignment of conditions, the study's data directory, and the export to tidy tables.
//!
//! The game server (crate `server`) owns HTTP, websockets and the games themselves; this crate
//! decides *what* each participant does next and remembers what they did. It is plain data and
//! functions, except [`store`] (the data directory's one layout, every listing of it and the
//! refusal logs), [`secrets`] and [`service`] (files), and [`export`] and [`results`] (read a data
//! directory's records and logs, write CSV and the report). The study file's parser reads no file
//! of its own: robot names are checked by the caller's [`RobotCheck`], `[texts]` files come
//! through the caller's reader ([`texts::TextsSection::load_files`]); layouts are found through
//! `layouts::find`. So the parser and its fuzzer build without tract (bots' `onnx` feature stays
//! off here). Nothing here reads a clock: times come in as [`Millis`] from the caller.
//!
//! Layout:
//! - [`config`]: the TOML study file ([`StudyConfig::parse`], [`StudyConfig::parse_with`] and its
//!   [`RobotCheck`], [`StudyConfig::embedded`]); `validate`: its checks.
//! - [`survey`]: questionnaire items and the check of answers.
//! - [`participant`]: participant ids from `?participant=` or Prolific's parameters ([`Entry`]).
//! - [`record`]: the participant's record (`study.json`): stages, games, decisions, answers.
//! - [`journey`]: the state machine over a record ([`Journey::advance`]); [`request`]: the
//!   [`GameRequest`] it hands the server for each game.
//! - [`observe`]: a finished game's log to the outcome the journey records (v for training rounds).
//! - [`links`]: signed entry links and per-participant completion codes (HMAC with the study secret).
//! - [`assign`]: the pure balanced [`Assigner`]; [`store`]: the data directory ([`StudyStore`]),
//!   whose module doc lists every file in it, and the listings every reader of a data directory
//!   uses ([`store::read_records`], [`store::game_logs`], [`store::data_files`]); `append`: the
//!   JSON-lines logs' one append and one read.
//! - [`service`]: the synchronous [`Service`] that owns the data directory for a server: the
//!   journeys in memory, browser secrets ([`secrets`]), log names, outcomes; [`view`]: what the
//!   participant's page and the admin see, as serde types.
//! - [`export`]: the data directory to CSV tables ([`export::tables`]).
//! - [`results`]: the paper's measures and statistics from a data directory (`report.json`,
//!   `measures.csv`, `report.html`; crate `analysis` counts and tests).
//! - [`tutorial`]: the practice game's checklist and its check from the game's kitchen events.
//! - [`texts`]: what the pages say (`[texts]`) and the study's computed duration; [`refusals`]:
//!   the device check's refusals (`device-refusals.jsonl`).
//! - [`full`]: the refusals of a full study (`study.target_per_condition`, `full-refusals.jsonl`).
//! - [`pairing`]: a condition's seats (people and robots), wait and fallback; [`lobby`]: the pure
//!   waiting room that groups arriving participants by condition and fires fallbacks on time.
//!
//! **Architecture invariant:** a participant's record is the whole truth about them and is only ever
//! replaced whole (atomically); the assignment log is append-only; no stage is entered twice, so a
//! finished game is never replayed and a condition never changes.

#![warn(missing_docs)]

mod append;
pub mod assign;
pub mod config;
pub mod export;
pub mod full;
pub mod journey;
pub mod links;
pub mod lobby;
pub mod observe;
pub mod pairing;
pub mod participant;
pub mod record;
pub mod refusals;
pub mod request;
pub mod results;
pub mod secrets;
pub mod service;
pub mod store;
pub mod survey;
pub mod texts;
pub mod tutorial;
mod validate;
pub mod view;

pub use assign::{Assigner, Pick};
pub use config::{BuiltinRobots, Condition, ConfigError, RobotCheck, StudyConfig, DEFAULT_TOML};
pub use journey::{Journey, JourneyError, JourneyEvent};
pub use observe::{game_outcome, ObserveError};
pub use participant::{Entry, EntryError, ParticipantId, ProlificIds};
pub use record::{
    Assignment, GameOutcome, GameRecord, GameResult, Millis, Slot, Stage, StudyRecord,
};
pub use request::GameRequest;
pub use service::{Entered, GameEnd, Service, ServiceError};
pub use store::{StoreError, StudyStore};
pub use survey::{Answer, ItemKind, SurveyItem};
pub use validate::launch_warnings;
