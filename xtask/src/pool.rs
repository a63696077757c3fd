//! A pool of the machine's cores for jobs that make more jobs: a model's
//! derivation, once done, makes the jobs that emit and present it, so that
//! they start while the longest derivation still runs instead of after
//! every derivation.

use std::sync::{Condvar, Mutex, MutexGuard};

/// The jobs waiting and how many are running.
struct State<J> {
    ready: Vec<J>,
    running: usize,
}

/// The pool's shared state and the signal that it changed.
struct Shared<J> {
    state: Mutex<State<J>>,
    changed: Condvar,
}

impl<J> Shared<J> {
    fn lock(&self) -> MutexGuard<'_, State<J>> {
        // A job that panicked leaves the state consistent (it only ever
        // holds the lock to push or pop), and its panic reaches the caller
        // when the scope ends.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Marks a job done when dropped, even by a panic, so that the other
/// threads never wait for a job that will not finish.
struct Running<'a, J>(&'a Shared<J>);

impl<J> Drop for Running<'_, J> {
    fn drop(&mut self) {
        self.0.lock().running -= 1;
        self.0.changed.notify_all();
    }
}

/// Runs `jobs`, and every job they make, on one thread per core, the
/// calling thread among them, until none is left. Whenever a thread is
/// free it takes the ready job of the least `key` (the first of equal
/// keys). Each job hands back the jobs it makes; a job's results go where
/// `work` puts them, so nothing here depends on which thread ran what.
pub fn run<J: Send, K: Ord>(
    jobs: Vec<J>,
    key: impl Fn(&J) -> K + Sync,
    work: impl Fn(J) -> Vec<J> + Sync,
) {
    let shared = Shared {
        state: Mutex::new(State {
            ready: jobs,
            running: 0,
        }),
        changed: Condvar::new(),
    };
    let worker = || {
        while let Some(job) = next(&shared, &key) {
            let running = Running(&shared);
            let more = work(job);
            // The new jobs are queued before this one counts as done, so
            // that no thread sees an empty pool in between and stops.
            shared.lock().ready.extend(more);
            drop(running);
        }
    };
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    std::thread::scope(|s| {
        for _ in 1..threads {
            s.spawn(worker);
        }
        worker();
    });
}

/// The next job to run, counted as running, or `None` once no job is ready
/// and none is running that could make one.
fn next<J, K: Ord>(shared: &Shared<J>, key: &impl Fn(&J) -> K) -> Option<J> {
    let mut state = shared.lock();
    loop {
        let best = (0..state.ready.len()).min_by_key(|&i| key(&state.ready[i]));
        if let Some(i) = best {
            state.running += 1;
            return Some(state.ready.remove(i));
        }
        if state.running == 0 {
            return None;
        }
        state = shared
            .changed
            .wait(state)
            .unwrap_or_else(|e| e.into_inner());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Every job made runs once, and the pool stops when the last is done.
    #[test]
    fn jobs_that_make_jobs_all_run() {
        let runs: Vec<AtomicUsize> = (0..64).map(|_| AtomicUsize::new(0)).collect();
        // Job n makes jobs 2n + 1 and 2n + 2: a tree over 0..64.
        run(
            vec![0usize],
            |&n| n,
            |n| {
                runs[n].fetch_add(1, Ordering::Relaxed);
                [2 * n + 1, 2 * n + 2]
                    .into_iter()
                    .filter(|&m| m < 64)
                    .collect()
            },
        );
        assert!(runs.iter().all(|r| r.load(Ordering::Relaxed) == 1));
    }

    /// A job that panics stops the pool's other threads from waiting for it:
    /// the panic reaches the caller instead of hanging the command.
    #[test]
    fn a_panicking_job_reaches_the_caller() {
        let r = std::panic::catch_unwind(|| {
            run(
                vec![0u8, 1],
                |&n| n,
                |n| {
                    assert!(n != 0, "job 0 panics");
                    Vec::new()
                },
            )
        });
        assert!(r.is_err());
    }
}
