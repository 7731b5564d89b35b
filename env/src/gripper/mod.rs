//! Grippers: a URDF plus a small JSON manifest, mapped onto the grasp frame of the design
//! (origin at the TCP between the fingertips, z = approach, x = closing, `width` = opening).
//!
//! [`GripperModel::load`] reads real-world URDFs: mimic joints, revolute linkage fingers,
//! `package://` URIs resolved against a root the caller gives, OBJ/STL/PLY/DAE collision meshes
//! with `scale`, missing inertials (filled in from the geometry) and fixed joints (merged).

pub use self::error::GripperError;
pub use self::gripper_model::{DEFAULT_DENSITY, GripperJoint, GripperLink, GripperModel, JointKind};
pub use self::manifest::GripperManifest;

mod error;
mod gripper_model;
mod manifest;
mod urdf_import;
