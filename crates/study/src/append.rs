//! Appending one JSON line to a file the study keeps as a log (refusals, waiting-room events): one
//! `write` of one whole line, so concurrent appends never interleave within a line.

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
