//! `Pool`: the worker threads a `VectorKitchen` keeps for its whole life, so that one call can hand
//! a share of its games to another core in about a microsecond. Each worker spins on its slot for a
//! while after finishing (the next call usually comes within microseconds) and only then parks on a
//! condition variable (a caller waiting for a worker spins 50 us, then parks too); waking a parked thread took ~100 us on the 2-core VM, as long as stepping a
//! thousand games. A worker that had to park spins only briefly the next time, so a caller that
//! calls rarely (a training loop between rollouts) does not lose a core to spinning.
//!
//! The pool owns no games: [`Pool::run`] lends every thread the same closure for the length of the
//! call and returns only when all of them are done with it. A worker that has not picked its task
//! up by the time the calling thread is done is not waited for: the caller takes the task back
//! (so a worker descheduled by a loaded machine does not hold the call up).

use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::SeqCst};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker that caught its last task while spinning spins for the next one.
const SPIN_LONG: Duration = Duration::from_micros(500);
/// How long a worker that had to park spins before parking again; also how long any waiting
/// thread spins before it starts yielding its core at each check.
const SPIN_SHORT: Duration = Duration::from_micros(50);

/// The closure of one call, its lifetime erased (see [`Pool::run`] for why that is sound).
#[derive(Clone, Copy)]
struct Task(*const (dyn Fn(usize) + Sync));

// SAFETY: the closure is `Sync`, and `Pool::run` keeps it alive until every worker is done with it.
unsafe impl Send for Task {}

/// One worker's mailbox, on its own cache lines so that the workers' spinning does not contend.
#[repr(align(128))]
struct Slot {
    /// The call's generation times 4 plus its phase here: [`IDLE`], [`POSTED`] or [`RUNNING`].
    state: AtomicU64,
    /// Whether the last task run here panicked.
    panicked: AtomicBool,
    /// Whether the worker is parked (or about to park) on `wake`.
    sleeping: AtomicBool,
    /// Whether the caller is parked (or about to park) on `done`, waiting for this worker.
    waiting: AtomicBool,
    task: Mutex<Option<Task>>,
    lock: Mutex<()>,
    wake: Condvar,
    done: Condvar,
}

/// Nothing to do (the last task is done, or was taken back before the worker began it).
const IDLE: u64 = 0;
/// A task waits for the worker.
const POSTED: u64 = 1;
/// The worker is running the task.
const RUNNING: u64 = 2;

struct Shared {
    slots: Vec<Slot>,
    stop: AtomicBool,
}

/// A fixed set of worker threads that each run one share of a call (see the module docs).
pub struct Pool {
    shared: Arc<Shared>,
    handles: Vec<JoinHandle<()>>,
    /// The generation of the last call.
    generation: Mutex<u64>,
}

impl Pool {
    /// Starts `workers` threads.
    pub fn new(workers: usize) -> std::io::Result<Pool> {
        let slots = (0..workers)
            .map(|_| Slot {
                state: AtomicU64::new(IDLE),
                panicked: AtomicBool::new(false),
                sleeping: AtomicBool::new(false),
                waiting: AtomicBool::new(false),
                task: Mutex::new(None),
                lock: Mutex::new(()),
                wake: Condvar::new(),
                done: Condvar::new(),
            })
            .collect();
        let shared = Arc::new(Shared {
            slots,
            stop: AtomicBool::new(false),
        });
        let mut pool = Pool {
            shared: shared.clone(),
            handles: Vec::with_capacity(workers),
            generation: Mutex::new(0),
        };
        for w in 0..workers {
            let shared = shared.clone();
            let handle = std::thread::Builder::new()
                .name(format!("coach-vector-{}", w + 1))
                .spawn(move || work(&shared, w))?;
            pool.handles.push(handle);
        }
        Ok(pool)
    }

    /// The number of worker threads (the caller is one more).
    pub fn workers(&self) -> usize {
        self.handles.len()
    }

    /// Runs `f(0)` on the calling thread and offers `f(1)` .. `f(threads - 1)` to workers, and
    /// returns when every one begun is done. A worker that has not begun its `f(k)` by the time
    /// `f(0)` returns does not run it (a slow or descheduled worker then costs the call nothing),
    /// so `f(0)` must leave nothing undone that a `f(k)` was to do (`VectorKitchen`'s threads take
    /// each other's runs of games). A panic in any of them is resumed here, after all are done.
    pub fn run(&self, threads: usize, f: &(dyn Fn(usize) + Sync)) {
        let helpers = threads.saturating_sub(1).min(self.workers());
        if helpers == 0 {
            f(0);
            return;
        }
        // One call at a time (a `VectorKitchen` is borrowed mutably for a call anyway).
        let mut generation = self.generation.lock().unwrap_or_else(|e| e.into_inner());
        *generation += 1;
        let gen = *generation << 2;
        // SAFETY: only the lifetime is erased; a worker uses `task` only after moving its slot
        // from `POSTED` to `RUNNING` and stores `IDLE` after its last use, and this function does
        // not return (or unwind) before every slot is `IDLE` again, taking back the ones still
        // `POSTED`; so `f` outlives every use.
        let task = Task(unsafe {
            std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), *const (dyn Fn(usize) + Sync)>(
                f as *const _,
            )
        });
        let slots = &self.shared.slots[..helpers];
        for slot in slots {
            *slot.task.lock().unwrap_or_else(|e| e.into_inner()) = Some(task);
            slot.panicked.store(false, SeqCst);
            slot.state.store(gen | POSTED, SeqCst);
            if slot.sleeping.load(SeqCst) {
                let _g = slot.lock.lock().unwrap_or_else(|e| e.into_inner());
                slot.wake.notify_one();
            }
        }
        let mine = panic::catch_unwind(AssertUnwindSafe(|| f(0)));
        let mut others_panicked = false;
        for slot in slots {
            if slot
                .state
                .compare_exchange(gen | POSTED, gen | IDLE, SeqCst, SeqCst)
                .is_ok()
            {
                continue; // taken back: the worker had not begun
            }
            let start = Instant::now();
            let mut spins = 0u32;
            while slot.state.load(SeqCst) != gen | IDLE {
                spins = spins.wrapping_add(1);
                if !spins.is_multiple_of(64) || start.elapsed() < SPIN_SHORT {
                    std::hint::spin_loop();
                    continue;
                }
                // The worker is slow or descheduled (a loaded machine): sleep until it is done,
                // so that this thread's spinning does not take the core it needs.
                let mut g = slot.lock.lock().unwrap_or_else(|e| e.into_inner());
                slot.waiting.store(true, SeqCst);
                while slot.state.load(SeqCst) != gen | IDLE {
                    g = slot.done.wait(g).unwrap_or_else(|e| e.into_inner());
                }
                slot.waiting.store(false, SeqCst);
            }
            others_panicked |= slot.panicked.load(SeqCst);
        }
        drop(generation);
        if let Err(p) = mine {
            panic::resume_unwind(p);
        }
        if others_panicked {
            panic!("a VectorKitchen worker thread panicked");
        }
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        self.shared.stop.store(true, SeqCst);
        for slot in &self.shared.slots {
            let _g = slot.lock.lock().unwrap_or_else(|e| e.into_inner());
            slot.wake.notify_one();
        }
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

/// Worker `w`'s loop: wait for a task (spinning, then parked), take it, run it, say so.
fn work(shared: &Shared, w: usize) {
    let slot = &shared.slots[w];
    let posted = || slot.state.load(SeqCst) & 3 == POSTED;
    let mut spin = SPIN_LONG;
    loop {
        let start = Instant::now();
        let mut spins = 0u32;
        let mut parked = false;
        while !posted() && !shared.stop.load(SeqCst) {
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) {
                std::hint::spin_loop();
                continue;
            }
            let waited = start.elapsed();
            if waited < SPIN_SHORT {
                continue;
            }
            if waited < spin {
                // Past the first stretch: stay ready, but let a loaded machine's others run.
                std::thread::yield_now();
                continue;
            }
            let mut g = slot.lock.lock().unwrap_or_else(|e| e.into_inner());
            slot.sleeping.store(true, SeqCst);
            while !posted() && !shared.stop.load(SeqCst) {
                g = slot.wake.wait(g).unwrap_or_else(|e| e.into_inner());
            }
            slot.sleeping.store(false, SeqCst);
            parked = true;
        }
        if shared.stop.load(SeqCst) {
            return;
        }
        // Caught while spinning: the calls come fast, so keep spinning long; else spin briefly.
        spin = if parked { SPIN_SHORT } else { SPIN_LONG };
        let cur = slot.state.load(SeqCst);
        let gen = cur & !3;
        if cur & 3 != POSTED
            || slot
                .state
                .compare_exchange(cur, gen | RUNNING, SeqCst, SeqCst)
                .is_err()
        {
            continue; // the caller took it back
        }
        let task = *slot.task.lock().unwrap_or_else(|e| e.into_inner());
        let ok = match task {
            // SAFETY: `Pool::run` keeps the closure alive until this slot is `IDLE` again.
            Some(Task(f)) => {
                panic::catch_unwind(AssertUnwindSafe(|| unsafe { (*f)(w + 1) })).is_ok()
            }
            None => true,
        };
        slot.panicked.store(!ok, SeqCst);
        slot.state.store(gen | IDLE, SeqCst);
        if slot.waiting.load(SeqCst) {
            let _g = slot.lock.lock().unwrap_or_else(|e| e.into_inner());
            slot.done.notify_one();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn every_item_is_done_once_and_the_borrow_ends_with_the_call() {
        let pool = Pool::new(2).unwrap();
        for call in 0..2000 {
            let threads = 1 + call % 3;
            let items = 1 + call % 97;
            let next = AtomicUsize::new(0);
            let done: Vec<AtomicUsize> = (0..items).map(|_| AtomicUsize::new(0)).collect();
            let ran: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
            pool.run(threads, &|t| {
                ran[t].fetch_add(1, SeqCst);
                loop {
                    let k = next.fetch_add(1, SeqCst);
                    match done.get(k) {
                        Some(d) => d.fetch_add(1, SeqCst),
                        None => break,
                    };
                }
            });
            assert!(done.iter().all(|d| d.load(SeqCst) == 1), "call {call}");
            assert_eq!(ran[0].load(SeqCst), 1);
            for (t, r) in ran.iter().enumerate().skip(1) {
                assert!(
                    r.load(SeqCst) <= usize::from(t < threads),
                    "call {call}, thread {t}"
                );
            }
            if call % 500 == 0 {
                // Long enough for the workers to park: the next call must wake them.
                std::thread::sleep(SPIN_LONG * 3);
            }
        }
    }

    #[test]
    fn a_worker_that_begins_is_waited_for() {
        let pool = Pool::new(1).unwrap();
        for _ in 0..20 {
            let worker_ran = AtomicBool::new(false);
            let started = AtomicBool::new(false);
            pool.run(2, &|t| {
                if t == 1 {
                    started.store(true, SeqCst);
                    std::thread::sleep(Duration::from_millis(5));
                    worker_ran.store(true, SeqCst);
                } else {
                    // Give the worker the time to take its task before returning.
                    let t0 = Instant::now();
                    while !started.load(SeqCst) && t0.elapsed() < Duration::from_millis(200) {
                        std::hint::spin_loop();
                    }
                }
            });
            assert_eq!(worker_ran.load(SeqCst), started.load(SeqCst));
        }
    }

    #[test]
    fn a_panic_on_a_worker_reaches_the_caller_and_the_pool_still_works() {
        let pool = Pool::new(1).unwrap();
        // The caller waits for the worker to begin, so that the worker's panic is certain.
        let begun = AtomicBool::new(false);
        let r = panic::catch_unwind(AssertUnwindSafe(|| {
            pool.run(2, &|t| {
                if t == 1 {
                    begun.store(true, SeqCst);
                    panic!("worker fails");
                }
                while !begun.load(SeqCst) {
                    std::hint::spin_loop();
                }
            });
        }));
        assert!(r.is_err());
        let r = panic::catch_unwind(AssertUnwindSafe(|| {
            pool.run(2, &|t| assert_ne!(t, 0, "caller fails"));
        }));
        assert!(r.is_err());
        let n = AtomicUsize::new(0);
        pool.run(2, &|_| {
            n.fetch_add(1, SeqCst);
        });
        assert!((1..=2).contains(&n.load(SeqCst)));
    }

    #[test]
    fn more_threads_than_workers_run_on_the_workers_there_are() {
        let pool = Pool::new(1).unwrap();
        let seen: Vec<AtomicUsize> = (0..5).map(|_| AtomicUsize::new(0)).collect();
        pool.run(5, &|t| {
            seen[t].fetch_add(1, SeqCst);
        });
        assert_eq!(seen[0].load(SeqCst), 1);
        assert!(seen[1].load(SeqCst) <= 1);
        assert!(seen[2..].iter().all(|s| s.load(SeqCst) == 0));
        drop(pool); // joins the worker
    }
}
