//! What both teach-sim worlds do the same way: the decision timer, the prior overrides, the scoped
//! worker pool that runs every (world, teacher, student) session, table headers and writing the
//! output files. Each world keeps only its own sessions, columns and file contents.

use super::{plot, Args};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use teacher::sim::DecisionTimer;
use teacher::Priors;

/// Records the wall time of every decision in nanoseconds.
#[derive(Default)]
pub(super) struct Timer {
    ns: Vec<u64>,
}

impl DecisionTimer for Timer {
    fn time<T, F: FnOnce() -> T>(&mut self, f: F) -> T {
        let start = Instant::now();
        let out = f();
        self.ns.push(start.elapsed().as_nanos() as u64);
        out
    }
}

/// The default priors with `--mu-gamma` / `--sigma-gamma` applied, validated.
pub(super) fn priors(args: &Args) -> anyhow::Result<Priors> {
    let mut priors = Priors::default();
    if let Some(m) = args.mu_gamma {
        priors.mu_gamma = m;
    }
    if let Some(s) = args.sigma_gamma {
        priors.sigma_gamma = s;
    }
    priors
        .validate()
        .map_err(anyhow::Error::msg)
        .context("prior overrides")?;
    Ok(priors)
}

/// One session to run: (world index, teacher index, student offset from `--seed`).
pub(super) type Job = (usize, usize, u64);

/// The sessions of one (world, teacher) cell, in student order, with all their decision times.
pub(super) struct CellRuns<R> {
    /// One result per student.
    pub runs: Vec<R>,
    /// Every decision's wall time in nanoseconds, sorted.
    pub ns: Vec<u64>,
}

impl<R> CellRuns<R> {
    /// The median decision time in microseconds (None when no decision was timed).
    pub fn median_decide_us(&self) -> Option<f64> {
        median_us(&self.ns)
    }
}

/// The median of sorted nanosecond times, in microseconds.
pub(super) fn median_us(ns: &[u64]) -> Option<f64> {
    (!ns.is_empty()).then(|| ns[ns.len() / 2] as f64 / 1000.0)
}

/// One finished session and its decision times (ns), filled in by whichever worker ran it.
type Slot<R> = Option<(R, Vec<u64>)>;

/// Runs `students` sessions for every (world, teacher) pair on `threads` scoped workers (default:
/// available parallelism) and returns the cells world-major, teacher-minor. `session` attaches
/// its own error context; the first error stops the workers and is returned. With `progress`, a
/// bar is drawn on stderr when it is a terminal.
pub(super) fn run_sessions<R: Send>(
    worlds: usize,
    teachers: usize,
    students: u64,
    threads: Option<usize>,
    progress: bool,
    session: impl Fn(Job, &mut Timer) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<CellRuns<R>>> {
    let n = students as usize;
    let jobs: Vec<Job> = (0..worlds)
        .flat_map(|w| (0..teachers).flat_map(move |t| (0..n).map(move |i| (w, t, i as u64))))
        .collect();
    let bar = ProgressBar::new(jobs.len() as u64);
    if progress && std::io::stderr().is_terminal() {
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} sessions, {elapsed} elapsed, eta {eta}",
            )
            .expect("static template"),
        );
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()))
        .max(1);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Slot<R>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    let first_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                if j >= jobs.len() || first_error.lock().expect("no panics").is_some() {
                    break;
                }
                let mut timer = Timer::default();
                match session(jobs[j], &mut timer) {
                    Ok(r) => results.lock().expect("no panics")[j] = Some((r, timer.ns)),
                    Err(e) => *first_error.lock().expect("no panics") = Some(e),
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = first_error.into_inner().expect("no panics") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("no panics").into_iter();
    let mut cells = Vec::with_capacity(worlds * teachers);
    for _ in 0..worlds * teachers {
        let mut runs = Vec::with_capacity(n);
        let mut ns = Vec::new();
        for _ in 0..n {
            let (r, t) = results
                .next()
                .flatten()
                .context("a session produced no result")?;
            runs.push(r);
            ns.extend(t);
        }
        ns.sort_unstable();
        cells.push(CellRuns { runs, ns });
    }
    Ok(cells)
}

/// A number with `digits` decimals, or `-` when absent.
pub(super) fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".to_string(), |v| format!("{v:.digits$}"))
}

/// Prints a markdown table header: the first column left-aligned, the rest right-aligned, each
/// padded to its width, then the dashed separator line.
pub(super) fn print_header(columns: &[(&str, usize)]) {
    let mut head = String::from("|");
    let mut rule = String::from("|");
    for (i, &(name, width)) in columns.iter().enumerate() {
        if i == 0 {
            head += &format!(" {name:<width$} |");
        } else {
            head += &format!(" {name:>width$} |");
        }
        rule += &"-".repeat(width + 2);
        rule.push('|');
    }
    println!("{head}");
    println!("{rule}");
}

/// The `--out-dir` directory, created on open; every write names the file on failure.
pub(super) struct OutDir<'a> {
    dir: &'a Path,
}

impl<'a> OutDir<'a> {
    /// Creates `dir` (and its parents) if needed.
    pub fn create(dir: &'a Path) -> anyhow::Result<OutDir<'a>> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(OutDir { dir })
    }

    /// Writes one file in the directory.
    pub fn write(&self, name: &str, bytes: &[u8]) -> anyhow::Result<()> {
        let path = self.dir.join(name);
        std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))
    }

    /// Lays out `figure` and writes it as `<stem>.svg` and `<stem>.png`.
    pub fn write_figure(&self, stem: &str, figure: &plot::Figure) -> anyhow::Result<()> {
        let scene = plot::layout(figure);
        self.write(&format!("{stem}.svg"), plot::to_svg(&scene).as_bytes())?;
        self.write(&format!("{stem}.png"), &plot::to_png(&scene)?)
    }

    /// The directory, for the closing message.
    pub fn path(&self) -> &Path {
        self.dir
    }
}
