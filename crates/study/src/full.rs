//! A full study's refusals: once every condition has `study.target_per_condition` participants,
//! a new id is turned away with the `[full]` page, and each refusal is one line of
//! `DATA/full-refusals.jsonl`, so the researcher can count the recruits who came too late (a
//! recruiting platform sees them as "returned").

use crate::participant::ParticipantId;
use crate::record::Millis;
use serde::{Deserialize, Serialize};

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

/// The file's lines are the store's: [`crate::store::record_full_refusal`] appends one,
/// [`crate::store::read_full_refusals`] reads them back (as `full::record` and `full::read`).
pub use crate::store::{read_full_refusals as read, record_full_refusal as record};
