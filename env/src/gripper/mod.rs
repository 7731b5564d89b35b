//! Grippers: a URDF plus a small JSON manifest, mapped onto the grasp frame of the design
//! (origin at the TCP between the fingertips, z = approach, x = closing, `width` = opening).
//!
//! [`GripperModel::load`] reads real-world URDFs: mimic joints, revolute linkage fingers,
//! `package://` URIs resolved against a root the caller gives, OBJ/STL/PLY/DAE collision meshes
//! with `scale`, missing inertials (filled in from the geometry) and fixed joints (merged). An
//! arm-plus-hand URDF is cut to its hand ([`find_hand`]); elements of other namespaces are
//! skipped ([`UrdfSource`]); a manifest is checked against the geometry it describes and can be
//! derived from it ([`derive_manifest`]); one grip-force rule sets every finger motor.
//! [`gripper_picture`] draws one open and closed, for a person to check.

pub use self::derive::{
    AXIS_SNAP, DEFAULT_GRIP_FORCE, Derived, ManifestOverrides, PLAUSIBLE_GRIP_FORCE, TCP_TIP_INSET, derive_manifest,
};
pub use self::error::GripperError;
pub use self::force::{MIN_LEVER, effort_force, levers};
pub use self::gripper_model::{
    DEFAULT_DENSITY, GripperJoint, GripperLink, GripperModel, JointKind, chain_poses, gripper_files,
};
pub use self::hand::{Hand, crop, find_hand, hand_robot, hands};
pub use self::manifest::{GripperManifest, MAX_MANIFEST_BYTES};
pub use self::measure::{PAD_REACH, Pads, centroid, link_points, shape_points};
pub use self::picture::{GRIPPER_PICTURE_SIZE, gripper_picture};
pub use self::urdf_check::{MAX_LINK_MASS, MAX_ORIGIN_OFFSET};
pub use self::urdf_import::Packages;
pub use self::urdf_source::{MAX_DAE_DEPTH, MAX_URDF_BYTES, MAX_URDF_DEPTH, UrdfSource};
pub use self::validate::{CLOSING_SHARE, TCP_SLACK, WIDTH_SLACK};

mod derive;
mod error;
mod force;
mod gripper_model;
mod hand;
mod manifest;
mod measure;
mod picture;
mod urdf_check;
mod urdf_import;
mod urdf_source;
mod validate;
