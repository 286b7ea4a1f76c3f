//! The experiment's markdown [`Table`] and its number formatting.

/// The teacher column's minimum width: room for names like `paper-drift:map`, and the width of
/// the tables published under `docs/teaching*`.
pub const TEACHER_WIDTH: usize = 16;

/// A number with `digits` decimals, or `-` when absent.
pub fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".to_string(), |v| format!("{v:.digits$}"))
}

/// A markdown table: the first column left-aligned, the rest right-aligned. Each column is as
/// wide as its widest cell or header (counted in characters) and never narrower than its minimum,
/// so widths are never kept apart from what they hold.
pub struct Table {
    headers: Vec<(&'static str, usize)>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these `(header, minimum width)` columns and no rows yet.
    pub fn new(headers: &[(&'static str, usize)]) -> Table {
        Table {
            headers: headers.to_vec(),
            rows: Vec::new(),
        }
    }

    /// Adds a row; it has one cell per column.
    pub fn row(&mut self, cells: Vec<String>) {
        debug_assert_eq!(cells.len(), self.headers.len());
        self.rows.push(cells);
    }

    /// The table as markdown lines (header, dashed rule, rows), each ending in a newline.
    pub fn render(&self) -> String {
        let widths: Vec<usize> = self
            .headers
            .iter()
            .enumerate()
            .map(|(i, &(name, min))| {
                self.rows
                    .iter()
                    .map(|r| r[i].chars().count())
                    .chain([name.chars().count(), min])
                    .max()
                    .unwrap_or(min)
            })
            .collect();
        let line = |cells: &mut dyn Iterator<Item = &str>| {
            let mut out = String::from("|");
            for (i, (cell, &width)) in cells.zip(&widths).enumerate() {
                if i == 0 {
                    out += &format!(" {cell:<width$} |");
                } else {
                    out += &format!(" {cell:>width$} |");
                }
            }
            out + "\n"
        };
        let mut out = line(&mut self.headers.iter().map(|h| h.0));
        out.push('|');
        for w in &widths {
            out += &"-".repeat(w + 2);
            out.push('|');
        }
        out.push('\n');
        for r in &self.rows {
            out += &line(&mut r.iter().map(String::as_str));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_columns_fit_their_widest_cell_and_keep_their_minimum() {
        let mut t = Table::new(&[("teacher", 10), ("µs", 0)]);
        t.row(vec!["a".into(), "12345".into()]);
        t.row(vec!["b".into(), "-".into()]);
        assert_eq!(
            t.render(),
            "| teacher    |    µs |\n|------------|-------|\n| a          | 12345 |\n| b          |     - |\n"
        );
    }
}
