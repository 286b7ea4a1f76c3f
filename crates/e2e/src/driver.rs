//! The chromedriver process: started on a free loopback port, stopped when dropped.

use crate::{http, Error, Result};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running chromedriver; killed (and reaped) on drop, so a failing test leaves no process behind.
#[derive(Debug)]
pub struct Chromedriver {
    child: Child,
    port: u16,
}

impl Chromedriver {
    /// Starts `program` (e.g. `/usr/bin/chromedriver`) and waits up to 15 s until it reports ready.
    pub fn start(program: &Path) -> Result<Chromedriver> {
        // Ask the OS for a free port, then hand it to chromedriver. Another process could take it in
        // between; on a test machine that race is rare, and it shows up as a clear start-up error.
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(|e| Error::Driver(format!("no free port: {e}")))?
            .port();
        let child = Command::new(program)
            .arg(format!("--port={port}"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| Error::Driver(format!("cannot run {}: {e}", program.display())))?;
        let mut driver = Chromedriver { child, port };
        driver.wait_ready(Duration::from_secs(15))?;
        Ok(driver)
    }

    /// The port chromedriver listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    fn wait_ready(&mut self, limit: Duration) -> Result<()> {
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Err(Error::Driver(format!("exited during start-up ({status})")));
            }
            if let Ok((200, v)) = http::request(self.port, "GET", "/status", None) {
                if v["value"]["ready"].as_bool() == Some(true) {
                    return Ok(());
                }
            }
            if start.elapsed() > limit {
                return Err(Error::Driver(format!("not ready after {limit:?}")));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Chromedriver {
    fn drop(&mut self) {
        // Our own child, by its handle: nothing else is touched.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The full path of `tool` on PATH (None when it is not installed).
pub fn which(tool: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(tool))
        .find(|p| p.is_file())
}
