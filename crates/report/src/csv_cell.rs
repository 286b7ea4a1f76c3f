//! CSV cells that a spreadsheet opens safely: every CSV coach writes (the study's tables, the
//! human-trials export, teach-sim's tables) passes its free text through [`safe_cell`].

use std::borrow::Cow;

/// A CSV cell as coach writes it: a cell a spreadsheet would read as a formula (it starts with
/// `=`, `+`, `-`, `@`, a tab or a carriage return) gets a leading `'` (OWASP's rule against CSV
/// injection), unless it is a plain number such as `-1` or `+2.5e-3`, which stays a number.
pub fn safe_cell(cell: &str) -> Cow<'_, str> {
    if risky(cell) {
        Cow::Owned(format!("'{cell}"))
    } else {
        Cow::Borrowed(cell)
    }
}

/// A cell as read back: [`safe_cell`] undone (the `'` is dropped only where it would have been
/// added), so a file coach wrote round-trips.
pub fn unescape_cell(cell: &str) -> &str {
    match cell.strip_prefix('\'') {
        Some(rest) if risky(rest) => rest,
        _ => cell,
    }
}

/// Whether [`safe_cell`] escapes `cell`: it starts like a formula and is not a plain number.
fn risky(cell: &str) -> bool {
    cell.starts_with(['=', '+', '-', '@', '\t', '\r']) && !plain_number(cell)
}

/// Whether `s` is a decimal number (sign, digits, point, exponent) and nothing else: `inf` and
/// `NaN`, which Rust would parse, are not.
fn plain_number(s: &str) -> bool {
    s.chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | 'e' | 'E'))
        && s.chars().any(|c| c.is_ascii_digit())
        && s.parse::<f64>().is_ok()
}

#[cfg(test)]
mod tests {
    use super::{safe_cell, unescape_cell};

    #[test]
    fn formulas_are_escaped_numbers_are_not_and_cells_round_trip() {
        let payload = r#"=HYPERLINK("https://evil.example/?x="&A1,"click")"#;
        assert_eq!(safe_cell(payload), format!("'{payload}"));
        for risky in ["+1+1", "-2-x", "@SUM(A1)", "\tx", "\rx", "-", "=1"] {
            assert!(safe_cell(risky).starts_with('\''), "{risky:?}");
            assert_eq!(unescape_cell(&safe_cell(risky)), risky);
        }
        for fine in ["-1", "+2.5e-3", "0", "text", "", "'quoted", "a=b"] {
            assert_eq!(safe_cell(fine), fine, "{fine:?}");
            assert_eq!(unescape_cell(&safe_cell(fine)), fine);
        }
        for not_numbers in ["-inf", "-NaN", "+e"] {
            assert!(safe_cell(not_numbers).starts_with('\''), "{not_numbers:?}");
        }
    }
}
