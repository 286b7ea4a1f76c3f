//! The first rows of each export table, for the admin page's preview. The cells are the ones
//! [`Tables::write_csv`] writes (made safe by [`report::safe_cell`]), already split into cells on
//! the server, so a preview cannot differ from the download and a newline inside a free-text
//! answer stays inside its cell.

use super::{safe_records, Tables};
use serde::Serialize;

/// How many rows of each table a preview holds at most.
pub const PREVIEW_ROWS: usize = 50;
/// How many characters of a cell a preview holds at most (longer cells end in `…`).
pub const PREVIEW_CELL_CHARS: usize = 200;

/// One table's preview: its header, how many rows it has and its first rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TablePreview {
    /// The file's name, e.g. `surveys.csv`.
    pub name: String,
    /// The number of rows in the whole table (the header not counted).
    pub total_rows: usize,
    /// The column names.
    pub header: Vec<String>,
    /// The first rows, at most the number asked for (and [`PREVIEW_ROWS`]).
    pub rows: Vec<Vec<String>>,
}

impl Tables {
    /// Each table's header and first `rows` rows (at most [`PREVIEW_ROWS`]), in the order of
    /// [`Tables::write_csv`], every cell cut to [`PREVIEW_CELL_CHARS`] characters.
    pub fn preview(&self, rows: usize) -> Result<Vec<TablePreview>, String> {
        let n = rows.min(PREVIEW_ROWS);
        Ok(vec![
            one("participants.csv", &self.participants, n)?,
            one("games.csv", &self.games, n)?,
            one("steps.csv", &self.steps, n)?,
            one("decisions.csv", &self.decisions, n)?,
            one("surveys.csv", &self.surveys, n)?,
            one("device_refusals.csv", &self.device_refusals, n)?,
            one("errors.csv", &self.errors, n)?,
        ])
    }
}

fn one<R: Serialize + Default>(name: &str, rows: &[R], n: usize) -> Result<TablePreview, String> {
    // Only the rows shown are spelled out: steps.csv has a row per step of every game.
    let (header, first) =
        safe_records(&rows[..rows.len().min(n)]).map_err(|e| format!("{name}: {e}"))?;
    Ok(TablePreview {
        name: name.to_string(),
        total_rows: rows.len(),
        header,
        rows: first
            .into_iter()
            .map(|r| r.into_iter().map(cut).collect())
            .collect(),
    })
}

/// A cell of at most [`PREVIEW_CELL_CHARS`] characters.
fn cut(cell: String) -> String {
    match cell.char_indices().nth(PREVIEW_CELL_CHARS) {
        Some((at, _)) => format!("{}…", &cell[..at]),
        None => cell,
    }
}
