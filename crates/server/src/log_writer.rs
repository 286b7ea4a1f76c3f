//! The log-writer thread: the `write(2)`s of every game's log, off the tick's runtime worker.
//!
//! A game's records are serialized on its tick into the game's [`Pending`] buffer, one whole line per
//! record, and the game queues the buffer here. One plain thread per process wakes at most every
//! [`CADENCE`], takes every queued buffer and writes each to its file in one `write`. So a tick does no
//! system call for its log, and 2,000 games cost the thread about one wake-up per cadence, not one per
//! line.
//!
//! The crash guarantee stays what it was with a write per record: `kill -9` loses at most the last
//! tick. A game's buffer never holds more than the lines since its previous tick: at the start of each
//! tick the game calls [`Pending::catch_up`], which writes the previous tick's lines itself if the
//! thread has not yet taken them (a stalled disk then slows that game, as every write did before, and
//! no more than one tick of lines is ever held in memory). Headers and end records are written at once
//! ([`Pending::write_now`]), so a game that is reported created or ended has that line on disk.
//!
//! A write error is kept in the buffer and returned by the game's next `catch_up`, which ends the game
//! with `log_error` as a failed write always did.

use std::fs::File;
use std::io::{self, Write};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;

/// How often the thread looks for queued lines at most: short against a tick, long enough that its
/// wake-ups are few.
pub const CADENCE: Duration = Duration::from_millis(5);

/// One game's log file and the lines serialized for it but not yet written.
pub struct Pending {
    inner: Mutex<Inner>,
}

struct Inner {
    file: File,
    /// Whole lines not yet written.
    lines: Vec<u8>,
    /// On the thread's queue (so it is queued once, however many records it gets).
    queued: bool,
    /// The thread's write failed; the game learns it at its next `catch_up`.
    error: Option<io::Error>,
}

impl Pending {
    /// An empty buffer for `file`.
    pub fn new(file: File) -> Arc<Pending> {
        Arc::new(Pending {
            inner: Mutex::new(Inner {
                file,
                lines: Vec::new(),
                queued: false,
                error: None,
            }),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Appends whole lines (the sink of the game's `sessionlog::Recorder`).
    fn append(&self, line: &[u8]) {
        self.lock().lines.extend_from_slice(line);
    }

    /// Hands the lines so far to the writer thread.
    pub fn submit(self: &Arc<Pending>) {
        let mut inner = self.lock();
        if inner.queued || inner.lines.is_empty() {
            return;
        }
        inner.queued = true;
        drop(inner);
        thread().queue(Arc::clone(self));
    }

    /// Writes what the thread has not taken yet, here and now, and returns any error it met: called at
    /// the start of every tick, so no more than one tick of lines is ever unwritten.
    pub fn catch_up(&self) -> io::Result<()> {
        let mut inner = self.lock();
        if let Some(e) = inner.error.take() {
            return Err(e);
        }
        inner.write()
    }

    /// Writes everything now (the header, the end record), even after an earlier failed write, whose
    /// error it then returns.
    pub fn write_now(&self) -> io::Result<()> {
        let mut inner = self.lock();
        let earlier = inner.error.take();
        let now = inner.write();
        earlier.map_or(now, Err)
    }

    /// Bytes serialized but not yet written (for tests).
    pub fn unwritten(&self) -> usize {
        self.lock().lines.len()
    }
}

impl Inner {
    fn write(&mut self) -> io::Result<()> {
        if self.lines.is_empty() {
            return Ok(());
        }
        let r = self.file.write_all(&self.lines);
        self.lines.clear();
        r
    }
}

/// The `Write` end a game's `Recorder` writes into: each `write_all` is one whole record.
pub struct Sink(pub Arc<Pending>);

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.append(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The queue the thread drains.
struct Thread {
    queue: Mutex<Vec<Arc<Pending>>>,
    wake: Condvar,
}

impl Thread {
    fn queue(&self, p: Arc<Pending>) {
        let mut q = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        q.push(p);
        if q.len() == 1 {
            self.wake.notify_one();
        }
    }

    fn run(&self) {
        let mut batch = Vec::new();
        loop {
            {
                let mut q = self.queue.lock().unwrap_or_else(|p| p.into_inner());
                while q.is_empty() {
                    q = self.wake.wait(q).unwrap_or_else(|p| p.into_inner());
                }
                std::mem::swap(&mut *q, &mut batch);
            }
            for p in batch.drain(..) {
                let mut inner = p.lock();
                inner.queued = false;
                if let Err(e) = inner.write() {
                    inner.error.get_or_insert(e);
                }
            }
            std::thread::sleep(CADENCE);
        }
    }
}

/// The process's writer thread, started on first use.
fn thread() -> &'static Thread {
    static THREAD: OnceLock<&'static Thread> = OnceLock::new();
    THREAD.get_or_init(|| {
        let t: &'static Thread = Box::leak(Box::new(Thread {
            queue: Mutex::new(Vec::new()),
            wake: Condvar::new(),
        }));
        std::thread::Builder::new()
            .name("coach-log-writer".into())
            .spawn(move || t.run())
            .expect("starting the log-writer thread");
        t
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn temp(name: &str) -> (std::path::PathBuf, File) {
        let dir = std::env::temp_dir().join(format!("coach-log-writer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        let file = File::create(&path).unwrap();
        (path, file)
    }

    fn on_disk(path: &std::path::Path) -> String {
        let mut s = String::new();
        File::open(path).unwrap().read_to_string(&mut s).unwrap();
        s
    }

    #[test]
    fn the_thread_writes_what_a_game_submits() {
        let (path, file) = temp("thread.jsonl");
        let p = Pending::new(file);
        let mut sink = Sink(Arc::clone(&p));
        sink.write_all(b"{\"t\":0}\n").unwrap();
        p.submit();
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while p.unwritten() > 0 && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(on_disk(&path), "{\"t\":0}\n");
    }

    #[test]
    fn a_tick_writes_the_previous_ticks_lines_the_thread_has_not_taken() {
        // Not submitted: as if the thread were stalled. The next tick's catch_up writes them, so at
        // most the current tick's lines are ever only in memory (what kill -9 may lose).
        let (path, file) = temp("catch-up.jsonl");
        let p = Pending::new(file);
        let mut sink = Sink(Arc::clone(&p));
        sink.write_all(b"{\"t\":0}\n").unwrap();
        assert_eq!(on_disk(&path), "");
        p.catch_up().unwrap();
        assert_eq!(on_disk(&path), "{\"t\":0}\n");
        sink.write_all(b"{\"t\":1}\n").unwrap();
        assert_eq!(p.unwritten(), 8);
        p.write_now().unwrap();
        assert_eq!(on_disk(&path), "{\"t\":0}\n{\"t\":1}\n");
    }
}
