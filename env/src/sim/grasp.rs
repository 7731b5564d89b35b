use serde::{Deserialize, Serialize};

use crate::math::{Isometry3, Real};

/// A parallel-jaw grasp in the design's grasp frame: origin at the TCP between the fingertips,
/// z = approach, x = closing direction; `width` is the opening to pre-shape to, m.
///
/// # Example
/// ```
/// # use r2s2r_env::prelude::*;
/// # use r2s2r_env::sim::Grasp;
/// // Top-down: approach along world −z (rotate 180° about x), closing along world x.
/// let pose = Isometry3::new(Vector3::new(0.0, 0.0, 0.06), Vector3::x() * std::f64::consts::PI);
/// let g = Grasp { pose, width: 0.07 };
/// assert!((g.pose * Vector3::z()).z < -0.99);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Grasp frame in the world.
    pub pose: Isometry3,
    /// Opening, m (range 0 to the gripper's `max_width`).
    pub width: Real,
}
