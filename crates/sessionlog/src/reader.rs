//! Reading logs: strict about what is written, forgiving about how a game stopped.
//!
//! Every complete line must be a valid record, and a bad one is reported by line number and field path
//! (`line 3: sparse_r_by_agent[1]: invalid type...`). Two ways a log legitimately stops short are not
//! errors: a last line cut off mid-write (no newline, JSON ends early) is dropped and reported in
//! [`Log::truncated`], and a missing end record leaves [`Log::end`] empty. Whether the records agree
//! with the game is [`crate::verify()`]'s question, not the reader's.

use crate::record::{EndRecord, Header, NoteRecord, StepRecord, FORMAT, VERSION};
use serde::de::DeserializeOwned;
use serde_json::Value;

/// A parsed log.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    /// The header (line 1).
    pub header: Header,
    /// Step records in file order.
    pub steps: Vec<StepRecord>,
    /// Notes in file order.
    pub notes: Vec<NoteRecord>,
    /// The end record, if the game finished cleanly.
    pub end: Option<EndRecord>,
    /// Set when the last line was cut off mid-write (and dropped).
    pub truncated: Option<Truncated>,
}

impl Log {
    /// Whether the log has its end record and no cut-off line.
    pub fn is_complete(&self) -> bool {
        self.end.is_some() && self.truncated.is_none()
    }
}

/// Where a log was cut off.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Truncated {
    /// 1-based line number of the partial line.
    pub line: usize,
    /// Bytes of it that were written.
    pub bytes: usize,
}

/// A log that cannot be read: which line, which field, what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {}{message}", field.as_ref().map(|f| format!("{f}: ")).unwrap_or_default())]
pub struct LogError {
    /// 1-based line number.
    pub line: usize,
    /// Field path inside the record (`joint_action[1]`, `layout.source`), when one is to blame.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl LogError {
    fn new(line: usize, field: Option<&str>, message: impl Into<String>) -> LogError {
        LogError {
            line,
            field: field.map(str::to_string),
            message: message.into(),
        }
    }
}

/// Parses a whole log.
pub fn read(text: &str) -> Result<Log, LogError> {
    let mut header: Option<Header> = None;
    let mut log_steps = Vec::new();
    let mut notes = Vec::new();
    let mut end: Option<EndRecord> = None;
    let mut truncated = None;
    let chunks: Vec<&str> = text.split_inclusive('\n').collect();
    for (i, chunk) in chunks.iter().enumerate() {
        let line = i + 1;
        let finished = chunk.ends_with('\n');
        let body = chunk.trim_end_matches('\n').trim_end_matches('\r');
        let value: Value = match serde_json::from_str(body) {
            Ok(v) => v,
            Err(e) if !finished && e.is_eof() => {
                if header.is_none() {
                    return Err(LogError::new(line, None, "the header line is cut off"));
                }
                truncated = Some(Truncated {
                    line,
                    bytes: chunk.len(),
                });
                break;
            }
            Err(_) if body.trim().is_empty() => {
                return Err(LogError::new(line, None, "empty line"));
            }
            Err(e) => return Err(LogError::new(line, None, format!("not valid JSON: {e}"))),
        };
        let Value::Object(mut obj) = value else {
            return Err(LogError::new(line, None, "a record must be a JSON object"));
        };
        let kind = match obj.remove("type") {
            Some(Value::String(s)) => s,
            Some(other) => {
                return Err(LogError::new(
                    line,
                    Some("type"),
                    format!("must be a string, found {other}"),
                ))
            }
            None => return Err(LogError::new(line, Some("type"), "missing")),
        };
        if end.is_some() {
            return Err(LogError::new(
                line,
                None,
                format!("a {kind} record after the end record"),
            ));
        }
        let obj = Value::Object(obj);
        match (kind.as_str(), header.is_some()) {
            ("header", false) => {
                check_version(line, &obj)?;
                header = Some(parse(line, obj)?);
            }
            ("header", true) => return Err(LogError::new(line, None, "a second header")),
            (_, false) => {
                return Err(LogError::new(
                    line,
                    Some("type"),
                    format!("the first line must be the header, found {kind:?}"),
                ))
            }
            ("step", true) => log_steps.push(parse::<StepRecord>(line, obj)?),
            ("note", true) => notes.push(parse::<NoteRecord>(line, obj)?),
            ("end", true) => end = Some(parse::<EndRecord>(line, obj)?),
            (other, true) => {
                return Err(LogError::new(
                    line,
                    Some("type"),
                    format!("unknown record type {other:?} (expected step, note or end)"),
                ))
            }
        }
    }
    let header = header.ok_or_else(|| LogError::new(1, None, "the log is empty (no header)"))?;
    Ok(Log {
        header,
        steps: log_steps,
        notes,
        end,
        truncated,
    })
}

/// Checks `format` and `version` before the rest, so a newer log says so instead of failing oddly.
fn check_version(line: usize, obj: &Value) -> Result<(), LogError> {
    match obj.get("format") {
        Some(Value::String(s)) if s == FORMAT => {}
        Some(other) => {
            return Err(LogError::new(
                line,
                Some("format"),
                format!("expected {FORMAT:?}, found {other}"),
            ))
        }
        None => return Err(LogError::new(line, Some("format"), "missing")),
    }
    match obj.get("version").and_then(Value::as_u64) {
        Some(v) if v >= 1 && v <= VERSION as u64 => Ok(()),
        Some(v) => Err(LogError::new(
            line,
            Some("version"),
            format!("unsupported version {v} (this coach reads 1 to {VERSION})"),
        )),
        None => Err(LogError::new(
            line,
            Some("version"),
            "missing or not a positive integer",
        )),
    }
}

/// Deserializes one record body, naming the field path on failure.
fn parse<T: DeserializeOwned>(line: usize, obj: Value) -> Result<T, LogError> {
    serde_path_to_error::deserialize(obj).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().to_string();
        // serde reports a missing field at its parent; name the field itself.
        let missing = message
            .strip_prefix("missing field `")
            .and_then(|s| s.split('`').next())
            .map(str::to_string);
        let field = match (path.as_str(), missing) {
            (".", Some(m)) => Some(m),
            (p, Some(m)) => Some(format!("{p}.{m}")),
            (".", None) => None,
            (p, None) => Some(p.to_string()),
        };
        LogError {
            line,
            field,
            message,
        }
    })
}
