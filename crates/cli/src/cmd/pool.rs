//! The one scoped worker pool of the cli: `coach play` (episodes) and `coach teach-sim`
//! (sessions) both run their jobs through [`run`]. It exists so that the rules live once: jobs
//! are taken in index order, results come back in index order, and the first error (the first
//! to happen) stops the workers from taking new jobs and is what the caller gets.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Runs `job(0..jobs)` on `threads` scoped workers (default: available parallelism, never more
/// than there are jobs) and returns the results in job order, or the first error.
pub fn run<R: Send>(
    jobs: usize,
    threads: Option<usize>,
    job: impl Fn(usize) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<R>> {
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()))
        .clamp(1, jobs.max(1));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..jobs).map(|_| None).collect());
    let first_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::SeqCst);
                if j >= jobs || first_error.lock().expect("no panics").is_some() {
                    break;
                }
                match job(j) {
                    Ok(r) => results.lock().expect("no panics")[j] = Some(r),
                    Err(e) => {
                        first_error.lock().expect("no panics").get_or_insert(e);
                        break;
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().expect("no panics") {
        return Err(e);
    }
    results
        .into_inner()
        .expect("no panics")
        .into_iter()
        .map(|r| r.ok_or_else(|| anyhow::anyhow!("a job produced no result")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_job_order() {
        let out = run(50, Some(3), |j| Ok(j * 2)).expect("no errors");
        assert_eq!(out, (0..50).map(|j| j * 2).collect::<Vec<_>>());
        assert!(run(0, None, Ok::<usize, anyhow::Error>)
            .expect("empty")
            .is_empty());
    }

    #[test]
    fn the_first_error_is_kept() {
        // One worker, so job 3 fails first and job 7 is never reached.
        let err = run(10, Some(1), |j| {
            if j == 3 || j == 7 {
                anyhow::bail!("job {j} failed")
            }
            Ok(j)
        })
        .expect_err("job 3 fails");
        assert_eq!(err.to_string(), "job 3 failed");
        // Many workers: whichever fails first wins, and it is never overwritten by a later one.
        let err = run(40, Some(4), |j| {
            if j >= 10 {
                std::thread::sleep(std::time::Duration::from_millis(5));
                anyhow::bail!("late {j}")
            }
            if j == 0 {
                anyhow::bail!("first")
            }
            Ok(j)
        })
        .expect_err("fails");
        assert_eq!(err.to_string(), "first");
    }
}
