//! Timings behind `r2s2r bench`: each stage's hot path, in-process, reported as medians.
//!
//! Criterion benches in `env/benches` measure the same functions with statistics; these
//! exist so that a user of the wheel, who has no cargo, can time their own machine.

pub use self::objects::{ObjectsBench, bench_objects};
pub use self::sensing::{SENSING_TASKS, SensingBenchParams, bench_sensing};

mod objects;
mod sensing;

/// Median of a list of durations in seconds.
pub(crate) fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 { xs[n / 2] } else { 0.5 * (xs[n / 2 - 1] + xs[n / 2]) }
}

/// CPU time of the whole process (all threads), s.
pub(crate) fn cpu_time_s() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; the clock id is a constant.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The 1-minute load average (NaN where /proc/loadavg cannot be read).
pub(crate) fn load1() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}
