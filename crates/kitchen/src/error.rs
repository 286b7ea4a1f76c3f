//! The crate's one error type: every failure names what was wrong and where (a JSON field path, a
//! layout, a CSV row), so callers can print it as is.

/// Any kitchen error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A value (state, action, trajectory, CSV cell) is malformed or does not fit the layout.
    /// `field` is a path such as `players[1].position`; it may be empty for a bare value.
    #[error("{}{}{problem}", .field, if .field.is_empty() { "" } else { ": " })]
    Invalid {
        /// Where, e.g. `objects[2].name`.
        field: String,
        /// What was wrong, e.g. `unknown object "carrot"`.
        problem: String,
    },
    /// A layout cannot be compiled into a kitchen.
    #[error("layout {layout}: {problem}")]
    Layout {
        /// The layout's name.
        layout: String,
        /// What was wrong.
        problem: String,
    },
    /// Text that should be JSON or CSV does not parse.
    #[error("{what}: {message}")]
    Syntax {
        /// What was being read, e.g. `trajectory JSON`.
        what: String,
        /// The parser's message (with line and column).
        message: String,
    },
}

impl Error {
    /// An [`Error::Invalid`] at `field`.
    pub fn invalid(field: impl Into<String>, problem: impl Into<String>) -> Error {
        Error::Invalid {
            field: field.into(),
            problem: problem.into(),
        }
    }

    /// The same error with `prefix` put in front of its field path (`[3]` + `.position`, `actions` + `[3]`).
    pub fn within(self, prefix: &str) -> Error {
        match self {
            Error::Invalid { field, problem } if !prefix.is_empty() => {
                let field = if field.is_empty() || field.starts_with('[') {
                    format!("{prefix}{field}")
                } else {
                    format!("{prefix}.{field}")
                };
                Error::Invalid { field, problem }
            }
            other => other,
        }
    }
}
