//! One WebDriver browser session: the few W3C calls the browser tests use.

use crate::{http, Chromedriver, Error, Result};
use base64::Engine;
use serde_json::{json, Value};
use std::path::Path;
use std::time::{Duration, Instant};

/// The element key of the W3C WebDriver protocol.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

/// Chromium's flags for every test browser: headless, no sandbox or GPU, no background traffic
/// (updates, sync, QUIC).
const HEADLESS_FLAGS: [&str; 8] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
];

/// A key the tests press (W3C WebDriver key code points).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Key {
    /// Arrow up.
    Up,
    /// Arrow down.
    Down,
    /// Arrow left.
    Left,
    /// Arrow right.
    Right,
    /// The space bar.
    Space,
    /// Enter.
    Enter,
}

impl Key {
    fn code(self) -> &'static str {
        match self {
            Key::Up => "\u{E013}",
            Key::Down => "\u{E015}",
            Key::Left => "\u{E012}",
            Key::Right => "\u{E014}",
            Key::Space => "\u{E00D}",
            Key::Enter => "\u{E007}",
        }
    }
}

/// A browser session; deleted (closing the browser) on drop.
#[derive(Debug)]
pub struct Session {
    port: u16,
    id: String,
}

impl Session {
    /// Opens a headless Chromium (`binary`) with the given command-line `args`.
    pub fn chromium(driver: &Chromedriver, binary: &Path, args: &[String]) -> Result<Session> {
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": binary.to_string_lossy(), "args": args},
        }}});
        Session::create(driver, &caps)
    }

    /// A session with the given W3C capabilities.
    fn create(driver: &Chromedriver, caps: &Value) -> Result<Session> {
        let port = driver.port();
        let v = call(port, "POST", "/session", Some(caps))?;
        let id = v["sessionId"]
            .as_str()
            .ok_or_else(|| Error::Protocol {
                call: "POST /session".into(),
                message: format!("no sessionId in {v}"),
            })?
            .to_string();
        Ok(Session { port, id })
    }

    /// Opens the browser the tests use: headless Chromium (`binary`) in a 1100x900 window, with
    /// its own profile directory and without background traffic (updates, sync, QUIC).
    pub fn headless_chromium(
        driver: &Chromedriver,
        binary: &Path,
        profile: &Path,
    ) -> Result<Session> {
        Session::headless_chromium_sized(driver, binary, profile, (1100, 900))
    }

    /// [`Session::headless_chromium`] in a window of `(width, height)` CSS pixels.
    pub fn headless_chromium_sized(
        driver: &Chromedriver,
        binary: &Path,
        profile: &Path,
        (width, height): (u32, u32),
    ) -> Result<Session> {
        let mut args: Vec<String> = HEADLESS_FLAGS.iter().map(|s| s.to_string()).collect();
        args.push(format!("--window-size={width},{height}"));
        args.push(format!("--user-data-dir={}", profile.display()));
        Session::chromium(driver, binary, &args)
    }

    /// Headless Chromium emulating a phone through chromedriver's `mobileEmulation`: a viewport of
    /// `(width, height)` CSS pixels at `pixel_ratio`, touch events and the given `user_agent` (a
    /// headless window alone cannot be made narrower than about 500 px).
    pub fn headless_chromium_mobile(
        driver: &Chromedriver,
        binary: &Path,
        profile: &Path,
        (width, height): (u32, u32),
        pixel_ratio: f64,
        user_agent: &str,
    ) -> Result<Session> {
        let mut args: Vec<String> = HEADLESS_FLAGS.iter().map(|s| s.to_string()).collect();
        args.push(format!("--user-data-dir={}", profile.display()));
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": binary.to_string_lossy(),
                "args": args,
                "mobileEmulation": {
                    "deviceMetrics": {"width": width, "height": height, "pixelRatio": pixel_ratio, "touch": true},
                    "userAgent": user_agent,
                },
            },
        }}});
        Session::create(driver, &caps)
    }

    fn cmd(&self, method: &str, rel: &str, body: Option<&Value>) -> Result<Value> {
        call(
            self.port,
            method,
            &format!("/session/{}{rel}", self.id),
            body,
        )
    }

    /// Navigates to `url` and waits for the page load.
    pub fn goto(&self, url: &str) -> Result<()> {
        self.cmd("POST", "/url", Some(&json!({ "url": url })))
            .map(drop)
    }

    /// Runs a synchronous script (a function body; `arguments` holds `args`) and returns its value.
    pub fn execute(&self, script: &str, args: Value) -> Result<Value> {
        self.cmd(
            "POST",
            "/execute/sync",
            Some(&json!({"script": script, "args": args})),
        )
    }

    /// Evaluates `expr` every 50 ms until it is truthy; returns its value, or an error after `limit`.
    pub fn wait_for(&self, expr: &str, limit: Duration) -> Result<Value> {
        let start = Instant::now();
        loop {
            let v = self.execute(&format!("return ({expr});"), json!([]))?;
            let truthy = !matches!(&v, Value::Null | Value::Bool(false))
                && v.as_f64() != Some(0.0)
                && v.as_str() != Some("");
            if truthy {
                return Ok(v);
            }
            if start.elapsed() > limit {
                return Err(Error::Protocol {
                    call: format!("wait_for({expr})"),
                    message: format!("still {v} after {limit:?}"),
                });
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Presses and releases each key in turn, holding each for `hold` and pausing `gap` after it.
    pub fn press(&self, keys: &[Key], hold: Duration, gap: Duration) -> Result<()> {
        let mut steps = Vec::new();
        for k in keys {
            steps.push(json!({"type": "keyDown", "value": k.code()}));
            steps.push(json!({"type": "pause", "duration": hold.as_millis() as u64}));
            steps.push(json!({"type": "keyUp", "value": k.code()}));
            steps.push(json!({"type": "pause", "duration": gap.as_millis() as u64}));
        }
        let body = json!({"actions": [{"type": "key", "id": "keyboard", "actions": steps}]});
        self.cmd("POST", "/actions", Some(&body)).map(drop)
    }

    /// The first element matching a CSS selector.
    pub fn find(&self, css: &str) -> Result<String> {
        let v = self.cmd(
            "POST",
            "/element",
            Some(&json!({"using": "css selector", "value": css})),
        )?;
        v[ELEMENT]
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| Error::Protocol {
                call: format!("find({css})"),
                message: format!("no element reference in {v}"),
            })
    }

    /// Types `text` into an element; for `<input type=file>` the text is a local file path.
    pub fn send_keys(&self, element: &str, text: &str) -> Result<()> {
        self.cmd(
            "POST",
            &format!("/element/{element}/value"),
            Some(&json!({ "text": text })),
        )
        .map(drop)
    }

    /// Clicks an element.
    pub fn click(&self, element: &str) -> Result<()> {
        self.cmd(
            "POST",
            &format!("/element/{element}/click"),
            Some(&json!({})),
        )
        .map(drop)
    }

    /// A PNG screenshot of the viewport.
    pub fn screenshot(&self) -> Result<Vec<u8>> {
        let v = self.cmd("GET", "/screenshot", None)?;
        let b64 = v.as_str().ok_or_else(|| Error::Protocol {
            call: "GET screenshot".into(),
            message: "value is not a string".into(),
        })?;
        base64::engine::general_purpose::STANDARD
            .decode(b64)
            .map_err(|e| Error::Protocol {
                call: "GET screenshot".into(),
                message: format!("not base64: {e}"),
            })
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let _ = call(self.port, "DELETE", &format!("/session/{}", self.id), None);
    }
}

/// One WebDriver call: the answer's `value`, or its W3C error.
fn call(port: u16, method: &str, path: &str, body: Option<&Value>) -> Result<Value> {
    let (status, mut v) = http::request(port, method, path, body)?;
    let value = v["value"].take();
    if status != 200 {
        return Err(Error::WebDriver {
            call: format!("{method} {path}"),
            error: value["error"].as_str().unwrap_or("unknown").to_string(),
            message: value["message"].as_str().unwrap_or_default().to_string(),
        });
    }
    Ok(value)
}
