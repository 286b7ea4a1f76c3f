//! Appending one JSON line to a file the study keeps as a log (refusals, waiting-room events): one
//! `write` of one whole line, so concurrent appends never interleave within a line; and reading
//! such a file back, each line one record.

use std::io::Write;
use std::path::Path;

/// Appends `line` and a newline to `path` (created if missing); `sync` also flushes it to disk.
pub(crate) fn append_line(path: &Path, line: &str, sync: bool) -> std::io::Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)?;
    f.write_all(format!("{line}\n").as_bytes())?;
    if sync {
        f.sync_data()?;
    }
    Ok(())
}

/// The text of `path`, or `None` when it does not exist (yet): how every log and record the
/// study keeps is read.
pub(crate) fn read_text(path: &Path) -> std::io::Result<Option<String>> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
    }
}

/// Every record of the JSON-lines file `path` (none when it does not exist yet; blank lines are
/// skipped); an unreadable line is an error naming the file and its line number.
pub(crate) fn read_lines<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>, String> {
    let Some(text) = read_text(path).map_err(|e| format!("{}: {e}", path.display()))? else {
        return Ok(Vec::new());
    };
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| format!("{}:{}: {e}", path.display(), i + 1))
        })
        .collect()
}
