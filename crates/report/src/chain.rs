//! An error and its causes on one line: `reading study.toml: No such file or directory`.
//!
//! Library errors print only their own context and return the cause from `source()` (the Rust API
//! guidelines' rule), so the cause is printed once, here, by walking the chain.

use std::error::Error;
use std::fmt;

/// Displays an error followed by each of its causes, separated by `": "`.
pub struct Chain<'a>(pub &'a (dyn Error + 'a));

impl fmt::Display for Chain<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)?;
        let mut cause = self.0.source();
        while let Some(c) = cause {
            write!(f, ": {c}")?;
            cause = c.source();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A context message with its cause, as a library error that prints only its own context.
    #[derive(Debug)]
    struct Context(&'static str, Box<dyn Error + 'static>);

    impl fmt::Display for Context {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(self.0)
        }
    }

    impl Error for Context {
        fn source(&self) -> Option<&(dyn Error + 'static)> {
            Some(self.1.as_ref())
        }
    }

    #[test]
    fn prints_every_cause_once_in_order() {
        let io = std::io::Error::other("disk on fire");
        let e = Context(
            "loading the study",
            Box::new(Context("reading a.toml", Box::new(io))),
        );
        assert_eq!(
            Chain(&e).to_string(),
            "loading the study: reading a.toml: disk on fire"
        );
        let plain = std::io::Error::other("alone");
        assert_eq!(Chain(&plain).to_string(), "alone");
    }
}
