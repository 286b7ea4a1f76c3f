//! A full study's refusals: once every condition has `study.target_per_condition` participants,
//! a new id is turned away with the `[full]` page, and each refusal is one line of
//! `DATA/full-refusals.jsonl`, so the researcher can count the recruits who came too late (a
//! recruiting platform sees them as "returned").

use crate::participant::ParticipantId;
use crate::record::Millis;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The full study's refusals file in a data directory.
pub const FULL_FILE: &str = "full-refusals.jsonl";

/// One participant turned away because the study was full.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FullRefusal {
    /// When (ms since the Unix epoch, server clock).
    pub at: Millis,
    /// The participant id of the entry link (already checked by [`ParticipantId::new`]).
    pub participant: ParticipantId,
    /// Where: `enter` (a new id) or `consent` (entered before the study filled up).
    pub stage: String,
}

/// Appends one refusal to `root`'s [`FULL_FILE`].
pub fn record(root: &Path, refusal: &FullRefusal) -> std::io::Result<()> {
    let line = serde_json::to_string(refusal).map_err(std::io::Error::other)?;
    crate::append::append_line(&root.join(FULL_FILE), &line, false)
}

/// Every refusal recorded in `root` (none without the file); a bad line is an error naming it.
pub fn read(root: &Path) -> Result<Vec<FullRefusal>, String> {
    crate::append::read_lines(&root.join(FULL_FILE))
}
