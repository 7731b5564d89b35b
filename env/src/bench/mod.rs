//! Timings behind `r2s2r bench`: each stage's hot path, in-process, reported as medians.
//!
//! Criterion benches in `env/benches` measure the same functions with statistics; these
//! exist so that a user of the wheel, who has no cargo, can time their own machine.

pub use self::objects::{ObjectsBench, bench_objects};

mod objects;

/// Median of a list of durations in seconds.
pub(crate) fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 { xs[n / 2] } else { 0.5 * (xs[n / 2 - 1] + xs[n / 2]) }
}
