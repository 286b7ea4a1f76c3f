//! What the shell does the same way for both teach-sim worlds: the decision timer (the clock), the
//! prior overrides and teacher lists of the arguments, running every (world, teacher, student)
//! session on the cli's worker pool (`cmd/pool.rs`) and writing the output files. The worlds, the
//! markdown table and the files' contents are `teaching::experiment`'s.

use super::Args;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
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

/// The `--teachers` list, or the world's own default (comma-separated) when it was not given.
pub(super) fn teacher_names(args: &Args, default: &str) -> Vec<String> {
    args.teachers
        .clone()
        .unwrap_or_else(|| default.split(',').map(str::to_string).collect())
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

/// The median of nanosecond times in microseconds, by the nearest-rank rule of
/// `report::quantile` (the one rule of every quantile the cli prints).
pub(super) fn median_us(ns: &[u64]) -> Option<f64> {
    let mut xs: Vec<f64> = ns.iter().map(|&n| n as f64).collect();
    report::quantile(&mut xs, 0.5).map(|q| q / 1000.0)
}

/// Runs `students` sessions for every (world, teacher) pair on `threads` workers of the cli's
/// pool and returns the cells world-major, teacher-minor. `session` attaches its own error
/// context; the first error stops the workers and is returned. With `progress`, a bar is drawn on
/// stderr when it is a terminal.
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
    let results = crate::cmd::pool::run(jobs.len(), threads, |j| {
        let mut timer = Timer::default();
        let r = session(jobs[j], &mut timer)?;
        bar.inc(1);
        Ok((r, timer.ns))
    });
    bar.finish_and_clear();
    let mut results = results?.into_iter();
    let mut cells = Vec::with_capacity(worlds * teachers);
    for _ in 0..worlds * teachers {
        let mut runs = Vec::with_capacity(n);
        let mut ns = Vec::new();
        for (r, t) in results.by_ref().take(n) {
            runs.push(r);
            ns.extend(t);
        }
        ns.sort_unstable();
        cells.push(CellRuns { runs, ns });
    }
    Ok(cells)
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
    pub fn write_figure(&self, stem: &str, figure: &::plot::Figure) -> anyhow::Result<()> {
        let scene = ::plot::layout(figure);
        self.write(&format!("{stem}.svg"), ::plot::to_svg(&scene).as_bytes())?;
        self.write(&format!("{stem}.png"), &::plot::to_png(&scene)?)
    }

    /// The directory, for the closing message.
    pub fn path(&self) -> &Path {
        self.dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_is_the_nearest_rank_one() {
        assert_eq!(median_us(&[]), None);
        assert_eq!(median_us(&[1000, 2000, 3000, 4000]), Some(2.0));
        assert_eq!(median_us(&[1000, 2000, 3000]), Some(2.0));
    }
}
