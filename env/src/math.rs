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
