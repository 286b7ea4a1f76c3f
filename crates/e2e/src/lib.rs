//! Support for the end-to-end browser tests: a chromedriver process and a small WebDriver client.
//!
//! The tests drive real headless Chromium through chromedriver's W3C WebDriver HTTP API. That API is
//! a handful of JSON-over-HTTP calls, so this crate speaks it directly over a blocking `TcpStream`
//! (one request per connection) instead of pulling in an async WebDriver crate and its TLS stack.
//!
//! # Layout
//! - [`http`]: one JSON request to a local HTTP server, one response.
//! - [`driver`]: starting chromedriver on a free port and stopping it on drop; finding tools on PATH.
//! - [`session`]: a browser session: navigate, run scripts, press keys, upload files, screenshots.

pub mod driver;
pub mod http;
pub mod session;

pub use driver::{which, Chromedriver};
pub use session::{Key, Session};

/// Why a WebDriver step failed, naming the call.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The socket to chromedriver failed.
    #[error("{call}")]
    Io {
        /// The request, e.g. `POST /session`.
        call: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// chromedriver answered something that is not the expected HTTP/JSON.
    #[error("{call}: bad answer: {message}")]
    Protocol {
        /// The request.
        call: String,
        /// What was wrong.
        message: String,
    },
    /// chromedriver reported a WebDriver error (`error`, `message` of the W3C error object).
    #[error("{call}: webdriver error `{error}`: {message}")]
    WebDriver {
        /// The request.
        call: String,
        /// The W3C error code, e.g. `no such element`.
        error: String,
        /// chromedriver's message.
        message: String,
    },
    /// chromedriver did not start or never became ready.
    #[error("chromedriver: {0}")]
    Driver(String),
}

/// This crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
