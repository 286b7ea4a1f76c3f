//! Recorded games in the reference's two exchange formats, as plain data (kitchen-rules.md 3.2, 3.3).
//!
//! # Why this crate exists
//!
//! The kitchen is the pure engine; the formats other programs keep games in are not part of the
//! rules. This crate reads and writes them on top of the kitchen, so the engine needs no CSV parser
//! and someone who wants only the engine does not get one.
//!
//! # What it owns
//!
//! - [`reference`]: the trajectory JSON of `AgentEvaluator.save_traj_as_json` ([`TrajectoryFile`]),
//!   decoded to [`Episode`]s ([`episode_from_trajectory`]) and written from them
//!   ([`trajectory_from_episodes`]).
//! - [`human`]: the human-trials CSV of `human_aware_rl` ([`HumanGame`], one row per step): read as
//!   the real 2019 files are, quirks included ([`human::read`]), and written in their spelling
//!   ([`human::write`]) so that coach's own games load with the field's tools.
//!
//! Reading is two-stage: text to raw data with JSON values left as they are, then raw data to typed
//! [`Episode`]s against a [`kitchen::Kitchen`], which validates every state and action and names
//! the failing one (`ep_states[0][12].players[1].position: ...`, `row 14, column state...`).
//!
//! **Invariants:** no I/O (text in, text out), no clock; bad input is a [`kitchen::Error`] naming the
//! row, column or field, never a panic.

#![warn(missing_docs)]

pub mod human;
pub mod reference;

pub use human::{
    check_human_layout, episode_from_human_game, human_trials_from_csv, human_trials_to_csv,
    joint_action_value, layout_cell, reference_layout_name, HumanGame, HumanStep,
};
pub use reference::{
    episode_from_trajectory, mdp_params, trajectory_from_episodes, Episode, TrajectoryFile,
};
