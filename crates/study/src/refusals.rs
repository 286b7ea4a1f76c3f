//! The device check's refusals: a participant sent away before consent (a phone, a small window,
//! no keyboard, an old browser) leaves one line in `DATA/device-refusals.jsonl`, so the researcher
//! can see how many recruits were turned away and why (a recruiting platform counts them as
//! "returned" with no reason).
//!
//! A refusal comes from the browser, so it is untrusted: [`Refusal::check`] bounds every field
//! before anything is written. Nothing here reads a clock or a file: the caller passes the time,
//! and the file is the store's ([`record_refusal`] and [`read_refusals`] live in [`crate::store`]).

use crate::record::Millis;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The refusals file in a study's data directory.
pub const REFUSALS_FILE: &str = "device-refusals.jsonl";

/// Longest user agent kept, in bytes (longer ones are refused, not cut).
pub const MAX_USER_AGENT: usize = 400;
/// Longest reason, in bytes (the page's ids are short words such as `small-window`).
pub const MAX_REASON: usize = 32;
/// Most reasons one refusal may list.
pub const MAX_REASONS: usize = 8;
/// Longest line written, in bytes (the fields' caps keep a line under it; escaping could not).
pub const MAX_LINE: usize = 1024;
/// The refusals file's cap: past it, refusals are counted in the server's log, not written.
pub const MAX_FILE: u64 = 2 * 1024 * 1024;
/// Bytes one client address may add to the file while the server runs (the server keeps the
/// count; docs/study-config.md).
pub const MAX_PER_ADDRESS: u64 = 64 * 1024;

/// What the page reports when its device check fails.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refusal {
    /// The participant id of the entry link, when the link had one (not verified: no consent yet).
    #[serde(default)]
    pub participant: Option<String>,
    /// Why, as the page's check ids: `small-window`, `touch-only`, `old-browser`.
    pub reasons: Vec<String>,
    /// The window's inner width in CSS pixels.
    pub width: u32,
    /// The window's inner height in CSS pixels.
    pub height: u32,
    /// The browser's user agent string.
    #[serde(default)]
    pub user_agent: String,
}

/// A refusal line as stored: the report and when it arrived.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RefusalLine {
    /// Arrival time, ms since the Unix epoch (server clock).
    pub at: Millis,
    /// The report.
    #[serde(flatten)]
    pub refusal: Refusal,
}

/// Why a refusal was not recorded.
#[derive(Debug, thiserror::Error)]
pub enum RefusalError {
    /// The report itself is unusable (a field too long, no reason, too many reasons, a
    /// participant id that is not one).
    #[error("device refusal: {0}")]
    Invalid(String),
    /// The file (or this address's share of it) is full.
    #[error("device refusal: {0}")]
    Full(String),
    /// The file could not be written.
    #[error("device refusal: {}: {source}", path.display())]
    Io {
        /// The refusals file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

impl Refusal {
    /// Checks the bounds of a report from a browser: the participant id's syntax (as an entry
    /// link's), each field's length, and the reasons' count.
    pub fn check(&self) -> Result<(), RefusalError> {
        let invalid = |m: String| Err(RefusalError::Invalid(m));
        if self.reasons.is_empty() || self.reasons.len() > MAX_REASONS {
            return invalid(format!(
                "reasons: between 1 and {MAX_REASONS} expected, got {}",
                self.reasons.len()
            ));
        }
        if let Some(p) = &self.participant {
            if let Err(why) = crate::ParticipantId::new(p) {
                return invalid(format!("participant {why}"));
            }
        }
        if self.user_agent.len() > MAX_USER_AGENT {
            return invalid(format!("user_agent is longer than {MAX_USER_AGENT} bytes"));
        }
        if let Some(r) = self
            .reasons
            .iter()
            .find(|r| r.is_empty() || r.len() > MAX_REASON)
        {
            return invalid(format!(
                "reasons[]: {} bytes; between 1 and {MAX_REASON} expected",
                r.len()
            ));
        }
        Ok(())
    }

    /// The line this refusal, received at `at`, is stored as (without the newline); refused past
    /// [`MAX_LINE`] bytes.
    pub fn line(&self, at: Millis) -> Result<String, RefusalError> {
        self.check()?;
        let line = RefusalLine {
            at,
            refusal: self.clone(),
        };
        let text =
            serde_json::to_string(&line).map_err(|e| RefusalError::Invalid(e.to_string()))?;
        if text.len() > MAX_LINE {
            return Err(RefusalError::Invalid(format!(
                "the report takes {} bytes; at most {MAX_LINE}",
                text.len()
            )));
        }
        Ok(text)
    }
}

pub use crate::store::{read_refusals, record_refusal};

#[cfg(test)]
mod tests {
    use super::*;

    fn phone() -> Refusal {
        Refusal {
            participant: Some("p1".into()),
            reasons: vec!["small-window".into(), "touch-only".into()],
            width: 390,
            height: 844,
            user_agent: "Mozilla/5.0 (iPhone)".into(),
        }
    }

    #[test]
    fn refusals_are_appended_and_read_back() {
        let dir = std::env::temp_dir().join(format!("coach-refusals-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(read_refusals(&dir).unwrap().is_empty());
        record_refusal(&dir, &phone(), 5).unwrap();
        record_refusal(&dir, &phone(), 7).unwrap();
        let lines = read_refusals(&dir).unwrap();
        assert_eq!(lines.len(), 2);
        assert_eq!((lines[0].at, lines[1].at), (5, 7));
        assert_eq!(lines[1].refusal, phone());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_bad_participant_id_or_a_long_reason_is_refused_and_lines_stay_short() {
        let mut r = phone();
        r.participant = Some("../../etc".into());
        assert!(r.check().unwrap_err().to_string().contains("participant"));
        r.participant = Some("x".repeat(300));
        assert!(r.check().is_err());
        let mut r = phone();
        r.reasons = vec!["r".repeat(MAX_REASON + 1)];
        assert!(r.check().unwrap_err().to_string().contains("reasons"));
        // Every field at its cap, with characters JSON escapes: still one short line, or refused.
        let mut r = phone();
        r.participant = Some("p".repeat(64));
        r.reasons = vec!["r".repeat(MAX_REASON); MAX_REASONS];
        r.user_agent = "u".repeat(MAX_USER_AGENT);
        assert!(r.line(1).unwrap().len() <= MAX_LINE);
        r.user_agent = "\u{1}".repeat(MAX_USER_AGENT);
        assert!(r.line(1).unwrap_err().to_string().contains("bytes"));
    }

    #[test]
    fn the_file_stops_at_its_cap() {
        let dir = std::env::temp_dir().join(format!("coach-refusals-cap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(REFUSALS_FILE);
        std::fs::write(&path, vec![b'x'; (MAX_FILE - 10) as usize]).unwrap();
        assert!(matches!(
            record_refusal(&dir, &phone(), 1),
            Err(RefusalError::Full(_))
        ));
        assert_eq!(std::fs::metadata(&path).unwrap().len(), MAX_FILE - 10);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_oversized_or_empty_report_is_refused_with_the_field_named() {
        let mut r = phone();
        r.user_agent = "x".repeat(MAX_USER_AGENT + 1);
        assert!(r.check().unwrap_err().to_string().contains("user_agent"));
        let mut r = phone();
        r.reasons.clear();
        assert!(r.check().unwrap_err().to_string().contains("reasons"));
        let bad: Result<Refusal, _> =
            serde_json::from_str(r#"{"reasons":["x"],"width":1,"height":1,"extra":1}"#);
        assert!(bad.is_err());
    }
}
