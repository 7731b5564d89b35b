//! A rayon pool per process, so that an env keeps working in a forked child.
//!
//! rayon's global pool does not survive `fork`: a child (Python's `multiprocessing` with the
//! `fork` start method, as `AsyncVectorEnv` uses by default on Linux) inherits a pool whose
//! threads do not exist, and the first parallel call waits forever. Every env call runs inside
//! a pool that is rebuilt when the process id changes.

use std::sync::{Arc, Mutex};

use rayon::ThreadPool;

static POOL: Mutex<Option<(u32, Arc<ThreadPool>)>> = Mutex::new(None);

/// Runs `f` inside this process's pool; parallel iterators within it use that pool.
pub(crate) fn in_process_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    let pool = {
        // A poisoned lock only means another thread panicked while holding it; the pool is intact.
        let mut slot = POOL.lock().unwrap_or_else(|e| e.into_inner());
        let pid = std::process::id();
        match &*slot {
            Some((p, pool)) if *p == pid => pool.clone(),
            _ => {
                // The parent's pool is a husk here; dropping it would signal threads that do
                // not exist, so it is leaked.
                if let Some(stale) = slot.take() {
                    std::mem::forget(stale);
                }
                let pool = Arc::new(rayon::ThreadPoolBuilder::new().build().expect("a rayon pool can be built"));
                *slot = Some((pid, pool.clone()));
                pool
            }
        }
    };
    pool.install(f)
}
