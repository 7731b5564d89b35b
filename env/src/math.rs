//! Numeric types and frame conventions.
//!
//! The core works in `f64` nalgebra types. rapier and parry work in `f32` glam types; the
//! conversions live here so that the precision change happens in exactly one place.

use rapier3d::math::{Pose as GPose, Rotation as GRot, Vector as GVec};

/// Scalar type of the core geometry.
pub type Real = f64;
/// A point in 3-D space, metres.
pub type Point3 = nalgebra::Point3<f64>;
/// A vector in 3-D space.
pub type Vector3 = nalgebra::Vector3<f64>;
/// A rigid transform (rotation, then translation).
pub type Isometry3 = nalgebra::Isometry3<f64>;
/// A unit quaternion rotation.
pub type UnitQuaternion = nalgebra::UnitQuaternion<f64>;
/// A translation.
pub type Translation3 = nalgebra::Translation3<f64>;

/// Converts a core point to rapier's `f32` glam vector.
pub fn to_glam_point(p: &Point3) -> GVec {
    GVec::new(p.x as f32, p.y as f32, p.z as f32)
}

/// Converts a core vector to rapier's `f32` glam vector.
pub fn to_glam_vector(v: &Vector3) -> GVec {
    GVec::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Converts a core isometry to rapier's `f32` pose.
pub fn to_glam_pose(iso: &Isometry3) -> GPose {
    let q = iso.rotation.quaternion();
    let rot = GRot::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
    GPose::from_parts(to_glam_vector(&iso.translation.vector), rot)
}

/// Converts rapier's `f32` pose to a core isometry.
pub fn from_glam_pose(pose: &GPose) -> Isometry3 {
    let t = pose.translation;
    let r = pose.rotation;
    let q = nalgebra::Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64);
    Isometry3::from_parts(
        nalgebra::Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(q),
    )
}

/// Angle between the body's z axis and world z: how far an upright object has tipped, radians.
pub fn tilt_angle(rotation: &UnitQuaternion) -> Real {
    let z = rotation * Vector3::z();
    z.z.clamp(-1.0, 1.0).acos()
}

/// The unit quaternion `[x, y, z, w]` of rotation matrix `r`, with `w ≥ 0` (one of the two
/// quaternions of every rotation, so equal rotations give equal quaternions).
pub fn quaternion_xyzw(r: &nalgebra::Matrix3<Real>) -> [Real; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*r));
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.i, s * q.j, s * q.k, s * q.w]
}

/// The rotation matrix of the quaternion `[x, y, z, w]`, normalized first.
pub fn rotation_of_xyzw(q: [Real; 4]) -> nalgebra::Matrix3<Real> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])).to_rotation_matrix().into_inner()
}

/// The rotation nearest `m` (the orthogonal polar factor, determinant +1): a network's float32
/// frames are rotations only to about 1e-4, and the simulator checks orthonormality at 1e-6.
pub fn nearest_rotation(m: &nalgebra::Matrix3<Real>) -> nalgebra::Matrix3<Real> {
    let svd = m.svd(true, true);
    let (Some(mut u), Some(vt)) = (svd.u, svd.v_t) else { return *m };
    if (u * vt).determinant() < 0.0 {
        u.column_mut(2).neg_mut();
    }
    u * vt
}
