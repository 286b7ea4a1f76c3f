//! Who a participant is, from the entry URL: `?participant=ID`, or Prolific's `PROLIFIC_PID`,
//! `STUDY_ID` and `SESSION_ID`. An id becomes a directory name, so it is validated strictly
//! (length and charset) before anything touches the disk.

use crate::config::ProlificSection;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Longest accepted id (Prolific's are 24 hex characters).
pub const MAX_ID_LEN: usize = 64;

/// A validated participant id: 1 to [`MAX_ID_LEN`] ASCII letters, digits, `-` or `_`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct ParticipantId(String);

impl ParticipantId {
    /// Checks `s` (what field it came from is the caller's to say).
    pub fn new(s: &str) -> Result<ParticipantId, String> {
        check_token(s)?;
        Ok(ParticipantId(s.to_string()))
    }

    /// The id as text (also its directory name).
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

fn check_token(s: &str) -> Result<(), String> {
    if s.is_empty() {
        return Err("is empty".into());
    }
    if s.len() > MAX_ID_LEN {
        return Err(format!(
            "is {} characters long; at most {MAX_ID_LEN}",
            s.len()
        ));
    }
    if let Some(c) = s
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '-' || *c == '_'))
    {
        return Err(format!(
            "contains {c:?}; only letters, digits, '-' and '_' are allowed"
        ));
    }
    Ok(())
}

impl TryFrom<String> for ParticipantId {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        ParticipantId::new(&s)
    }
}

impl From<ParticipantId> for String {
    fn from(p: ParticipantId) -> String {
        p.0
    }
}

impl fmt::Display for ParticipantId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Prolific's three ids, as given in the entry URL.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProlificIds {
    /// `PROLIFIC_PID`.
    pub pid: String,
    /// `STUDY_ID`.
    pub study_id: String,
    /// `SESSION_ID`.
    pub session_id: String,
}

/// A participant arriving: the id to file them under and, from Prolific, its ids.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The id (Prolific's PID when there is one).
    pub participant: ParticipantId,
    /// Prolific's ids, when the URL carried them.
    pub prolific: Option<ProlificIds>,
}

/// Why an entry URL is refused (the page shows the reason).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EntryError {
    /// Neither `participant` nor `PROLIFIC_PID`.
    #[error("no participant id in the link: expected ?participant=ID{}", if *.0 { " or Prolific's PROLIFIC_PID" } else { "" })]
    Missing(bool),
    /// A Prolific-only study reached without Prolific's ids.
    #[error("this study is run through Prolific: open it from Prolific's link (PROLIFIC_PID is missing)")]
    NotProlific,
    /// A parameter that fails the id rules.
    #[error("URL parameter {param}: {reason}")]
    Bad {
        /// The parameter name.
        param: &'static str,
        /// Why.
        reason: String,
    },
    /// The same parameter twice with different values, or `participant` disagreeing with `PROLIFIC_PID`.
    #[error("URL parameters disagree: {0}")]
    Conflict(String),
}

const KNOWN: [&str; 4] = ["participant", "PROLIFIC_PID", "STUDY_ID", "SESSION_ID"];

impl Entry {
    /// Reads the entry URL's decoded query pairs; other parameters are ignored (Prolific and
    /// recruiters add their own).
    pub fn from_query<'a, I>(pairs: I, prolific: &ProlificSection) -> Result<Entry, EntryError>
    where
        I: IntoIterator<Item = (&'a str, &'a str)>,
    {
        let mut found: [Option<&str>; 4] = [None; 4];
        for (k, v) in pairs {
            let Some(i) = KNOWN.iter().position(|n| *n == k) else {
                continue;
            };
            match found[i] {
                Some(old) if old != v => {
                    return Err(EntryError::Conflict(format!(
                        "{k} is given twice ({old:?} and {v:?})"
                    )))
                }
                _ => found[i] = Some(v),
            }
        }
        let [participant, pid, study, session] = found;
        let id = |param: &'static str, v: &str| {
            ParticipantId::new(v).map_err(|reason| EntryError::Bad { param, reason })
        };
        if prolific.enabled {
            if let Some(pid) = pid {
                let participant_id = id("PROLIFIC_PID", pid)?;
                if let Some(p) = participant.filter(|p| *p != pid) {
                    return Err(EntryError::Conflict(format!(
                        "participant={p:?} but PROLIFIC_PID={pid:?}"
                    )));
                }
                let study_id = id("STUDY_ID", study.unwrap_or(""))?;
                let session_id = id("SESSION_ID", session.unwrap_or(""))?;
                return Ok(Entry {
                    participant: participant_id,
                    prolific: Some(ProlificIds {
                        pid: pid.to_string(),
                        study_id: study_id.to_string(),
                        session_id: session_id.to_string(),
                    }),
                });
            }
            if prolific.required {
                return Err(EntryError::NotProlific);
            }
        }
        match participant {
            Some(p) => Ok(Entry {
                participant: id("participant", p)?,
                prolific: None,
            }),
            None => Err(EntryError::Missing(prolific.enabled)),
        }
    }
}
