use serde::{Deserialize, Serialize};

use super::SimError;
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion};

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

impl Grasp {
    /// A grasp from a row-major 4×4 homogeneous matrix (16 numbers, metres); the 3×3 block must
    /// be a rotation.
    pub fn from_row_major(m: &[Real], width: Real) -> Result<Grasp, SimError> {
        let bad =
            |value: String, reason: &str| SimError::BadGrasp { index: 0, field: "pose", value, reason: reason.into() };
        if m.len() != 16 || m.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!("{} numbers", m.len()), "must be 16 finite numbers (a 4x4 matrix)"));
        }
        let h = nalgebra::Matrix4::from_row_slice(m);
        let r = h.fixed_view::<3, 3>(0, 0).into_owned();
        if (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max() > 1e-6 || r.determinant() < 0.0 {
            return Err(bad(format!("{r}"), "the 3x3 block must be a rotation (orthonormal, det +1)"));
        }
        let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
        Ok(Grasp { pose: Isometry3::from_parts(Translation3::new(h[(0, 3)], h[(1, 3)], h[(2, 3)]), rot), width })
    }
}
