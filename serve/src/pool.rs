//! The bounded solve pool: at most `workers` solves run at once on blocking threads,
//! at most `queue` more wait; beyond that a request is refused (503). A job whose
//! request goes away (the client disconnected) is cancelled: one still waiting never
//! runs, a running one is handed a [`Cancel`] token that fires.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use copath::{Cancel, CancelOnDrop};
use tokio::sync::Semaphore;

use crate::error::ApiError;

/// Bounded blocking work: a running permit per worker, an admission permit per
/// running or waiting job.
#[derive(Debug)]
pub struct Pool {
    run: Arc<Semaphore>,
    admit: Arc<Semaphore>,
    running: Arc<AtomicUsize>,
    waiting: Arc<AtomicUsize>,
    cancelled: Arc<AtomicU64>,
}

/// Keeps a counter raised while alive.
struct Raised(Arc<AtomicUsize>);

impl Raised {
    fn new(c: &Arc<AtomicUsize>) -> Raised {
        c.fetch_add(1, Ordering::Relaxed);
        Raised(Arc::clone(c))
    }
}

impl Drop for Raised {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

impl Pool {
    /// A pool of `workers` (at least 1) with room for `queue` waiting jobs.
    pub fn new(workers: usize, queue: usize) -> Pool {
        let workers = workers.max(1);
        Pool {
            run: Arc::new(Semaphore::new(workers)),
            admit: Arc::new(Semaphore::new(workers + queue)),
            running: Arc::new(AtomicUsize::new(0)),
            waiting: Arc::new(AtomicUsize::new(0)),
            cancelled: Arc::new(AtomicU64::new(0)),
        }
    }

    /// Runs `job` on a blocking thread when a worker is free, with a token that fires
    /// when the request goes away: `job` puts it in the limits of its solves.
    ///
    /// A job waits for a worker inside this future: when the client goes away, the
    /// request's future is dropped and a job that has not started never runs; one that
    /// runs sees its token cancelled, and its solve stops at the next check.
    ///
    /// # Errors
    /// 503 `queue_full` when every worker is busy and the queue is full.
    pub async fn run<T: Send + 'static>(
        &self,
        job: impl FnOnce(&Cancel) -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let full = || {
            ApiError::unavailable(
                "queue_full",
                "every solve worker is busy and the queue is full; retry later",
                1,
            )
        };
        let admitted = Arc::clone(&self.admit)
            .try_acquire_owned()
            .map_err(|_| full())?;
        let waiting = Raised::new(&self.waiting);
        let permit = Arc::clone(&self.run)
            .acquire_owned()
            .await
            .map_err(|_| full())?;
        drop(waiting);
        let running = Arc::clone(&self.running);
        let cancelled = Arc::clone(&self.cancelled);
        let cancel = Cancel::new();
        // Dropped with this future when the client goes away, and then cancels.
        let guard = CancelOnDrop::new(cancel.clone());
        let handle = tokio::task::spawn_blocking(move || {
            let _held = (permit, admitted, Raised::new(&running));
            let out = job(&cancel);
            if cancel.is_cancelled() {
                cancelled.fetch_add(1, Ordering::Relaxed);
            }
            out
        });
        let out = handle
            .await
            .map_err(|e| ApiError::internal(format!("a solve failed: {e}")));
        guard.disarm();
        out
    }

    /// Jobs cancelled while running, since the start.
    pub fn cancelled(&self) -> u64 {
        self.cancelled.load(Ordering::Relaxed)
    }

    /// Jobs running now.
    pub fn running(&self) -> usize {
        self.running.load(Ordering::Relaxed)
    }

    /// Jobs waiting for a worker.
    pub fn waiting(&self) -> usize {
        self.waiting.load(Ordering::Relaxed)
    }
}
