//! Runs core work without the GIL, turning panics and errors into Python exceptions.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

use pyo3::prelude::*;

use crate::error::Error;

/// Calls of [`run`] in progress: a panic while any is running is reported through its error,
/// not printed by the default hook as well.
static RUNNING: AtomicUsize = AtomicUsize::new(0);
/// Where the last such panic happened (`file:line`), for the error's message.
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Installs, once, a panic hook that records where a panic inside [`run`] happened (on any
/// thread: rayon workers re-raise theirs in the caller) instead of printing a backtrace line.
fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if RUNNING.load(Ordering::SeqCst) == 0 {
                return previous(info);
            }
            let at = info.location().map(|l| format!("{}:{}", l.file(), l.line()));
            *LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()) = at;
        }));
    });
}

/// Releases the GIL for `f`, catches any panic, and maps the error. Every call that can take
/// more than about a millisecond goes through here; inputs are owned values by then. A panic
/// becomes [`Error::Panic`] with its message and where it happened.
pub fn run<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> Result<T, Error> + Send,
{
    install_hook();
    RUNNING.fetch_add(1, Ordering::SeqCst);
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    RUNNING.fetch_sub(1, Ordering::SeqCst);
    match out {
        Ok(r) => r.map_err(PyErr::from),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            let at = LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()).take();
            Err(Error::Panic(match at {
                Some(at) => format!("{msg} (at {at})"),
                None => msg,
            })
            .into())
        }
    }
}

/// A progress bar on stderr (drawn only when stderr is a terminal).
pub fn progress(len: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>10} [{bar:30}] {pos}/{len} ({elapsed}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}
