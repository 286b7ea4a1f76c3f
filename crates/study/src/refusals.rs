//! The device check's refusals: a participant sent away before consent (a phone, a small window,
//! no keyboard, an old browser) leaves one line in `DATA/device-refusals.jsonl`, so the researcher
//! can see how many recruits were turned away and why (a recruiting platform counts them as
//! "returned" with no reason).
//!
//! A refusal comes from the browser, so it is untrusted: [`Refusal::check`] bounds every field
//! before anything is written. Nothing here reads a clock; the caller passes the time.

use crate::record::Millis;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The refusals file in a study's data directory.
pub const REFUSALS_FILE: &str = "device-refusals.jsonl";

/// Longest participant id, user agent or reason kept (longer ones are refused, not cut).
const MAX_FIELD: usize = 300;
/// Most reasons one refusal may list.
const MAX_REASONS: usize = 8;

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
    /// The report itself is unusable (a field too long, no reason, too many reasons).
    #[error("device refusal: {0}")]
    Invalid(String),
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
    /// Checks the bounds of a report from a browser.
    pub fn check(&self) -> Result<(), RefusalError> {
        let long = |what: &str, s: &str| {
            (s.chars().count() > MAX_FIELD).then(|| {
                RefusalError::Invalid(format!("{what} is longer than {MAX_FIELD} characters"))
            })
        };
        if self.reasons.is_empty() || self.reasons.len() > MAX_REASONS {
            return Err(RefusalError::Invalid(format!(
                "reasons: between 1 and {MAX_REASONS} expected, got {}",
                self.reasons.len()
            )));
        }
        let fields = self
            .participant
            .iter()
            .map(|p| ("participant", p.as_str()))
            .chain(std::iter::once(("user_agent", self.user_agent.as_str())))
            .chain(self.reasons.iter().map(|r| ("reasons[]", r.as_str())));
        for (what, s) in fields {
            if let Some(e) = long(what, s) {
                return Err(e);
            }
        }
        Ok(())
    }
}

/// Appends `refusal`, received at `at`, to the refusals file of data directory `root`.
pub fn record_refusal(root: &Path, refusal: &Refusal, at: Millis) -> Result<(), RefusalError> {
    refusal.check()?;
    let path = root.join(REFUSALS_FILE);
    let line = RefusalLine {
        at,
        refusal: refusal.clone(),
    };
    let text = serde_json::to_string(&line).map_err(|e| RefusalError::Invalid(e.to_string()))?;
    crate::append::append_line(&path, &text, false).map_err(|source| RefusalError::Io {
        path: path.clone(),
        source,
    })
}

/// Every refusal recorded in data directory `root` (none when the file does not exist yet);
/// an unreadable line is an error naming its line number.
pub fn read_refusals(root: &Path) -> Result<Vec<RefusalLine>, String> {
    let path = root.join(REFUSALS_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| format!("{}:{}: {e}", path.display(), i + 1))
        })
        .collect()
}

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
    fn an_oversized_or_empty_report_is_refused_with_the_field_named() {
        let mut r = phone();
        r.user_agent = "x".repeat(MAX_FIELD + 1);
        assert!(r.check().unwrap_err().to_string().contains("user_agent"));
        let mut r = phone();
        r.reasons.clear();
        assert!(r.check().unwrap_err().to_string().contains("reasons"));
        let bad: Result<Refusal, _> =
            serde_json::from_str(r#"{"reasons":["x"],"width":1,"height":1,"extra":1}"#);
        assert!(bad.is_err());
    }
}
