use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::GripperError;
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion, Vector3};

/// What a URDF does not say about a gripper: where its TCP is, which joint drives it and how
/// far, how hard it squeezes, and which links are the fingers.
///
/// Stored as JSON next to the URDF (`manifest.json`).
///
/// # Example
/// ```
/// # use r2s2r_env::gripper::GripperManifest;
/// let m: GripperManifest = serde_json::from_str(r#"{
///     "name": "toy", "tcp_link": "palm", "tcp_xyz": [0, 0, 0.1],
///     "approach_axis": [0, 0, 1], "closing_axis": [0, 1, 0],
///     "drive_joint": "left", "open_value": 0.04, "closed_value": 0.0,
///     "max_width": 0.08, "force_limit": 40.0, "finger_links": ["lf", "rf"]
/// }"#).unwrap();
/// assert_eq!(m.max_width, 0.08);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperManifest {
    /// Name of the gripper, e.g. `panda`.
    pub name: String,
    /// The link the TCP is given in; it must be rigidly attached to the root (palm).
    pub tcp_link: String,
    /// TCP position in `tcp_link`'s frame, m: the point midway between the fingertips.
    pub tcp_xyz: [Real; 3],
    /// Approach direction (palm towards fingertips) in `tcp_link`'s frame; becomes grasp z.
    pub approach_axis: [Real; 3],
    /// Closing direction in `tcp_link`'s frame, perpendicular to the approach; becomes grasp x.
    pub closing_axis: [Real; 3],
    /// The joint whose value sets the opening; every other moving joint must mimic it.
    pub drive_joint: String,
    /// Drive joint value when fully open (`max_width`), m or rad.
    pub open_value: Real,
    /// Drive joint value when fully closed (zero width), m or rad.
    pub closed_value: Real,
    /// Gap between the finger pads when fully open, m (range 0.01-0.3).
    pub max_width: Real,
    /// Grip force per finger at the pads, N (range 1-1000). It caps every finger motor: a
    /// prismatic one directly, a revolute one through its lever to the pad. When absent the
    /// drive joint's URDF `effort` is used (over its lever) and loading says so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_limit: Option<Real>,
    /// The two fingertip links (one per side). A body touched by both (or their descendants)
    /// is between the fingers.
    pub finger_links: [String; 2],
    /// How each derived value was found, by field (written by `grippers import`; not read).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub derivation: BTreeMap<String, String>,
}

/// Largest gripper manifest read, bytes: a manifest is a dozen fields (about 1 kB, with the
/// derivation notes of `grippers import` a few kB).
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;

impl GripperManifest {
    /// Reads and validates a manifest file: a regular UTF-8 file of at most [`MAX_MANIFEST_BYTES`].
    pub fn load(path: &Path) -> Result<GripperManifest, GripperError> {
        let text = crate::io::read_regular_text(path, MAX_MANIFEST_BYTES)
            .map_err(|source| GripperError::Io { path: path.into(), source })?;
        let m: GripperManifest = serde_json::from_str(&text)
            .map_err(|e| GripperError::Manifest { path: path.into(), message: e.to_string() })?;
        m.validate(path)?;
        Ok(m)
    }

    /// The grasp frame in `tcp_link`'s frame: origin at `tcp_xyz`, x along `closing_axis`,
    /// z along `approach_axis`.
    pub fn grasp_frame(&self) -> Isometry3 {
        let x = Vector3::from(self.closing_axis).normalize();
        let z = Vector3::from(self.approach_axis).normalize();
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[x, z.cross(&x), z]);
        Isometry3::from_parts(
            Translation3::from(Vector3::from(self.tcp_xyz)),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Checks each field on its own (ranges, finite, perpendicular axes); the URDF is checked
    /// against it when the gripper is assembled.
    pub fn validate(&self, path: &Path) -> Result<(), GripperError> {
        let bad = |field, value: String, reason: &str| {
            Err(GripperError::BadManifest { path: path.into(), field, value, reason: reason.into() })
        };
        if !(0.01..=0.3).contains(&self.max_width) {
            return bad("max_width", self.max_width.to_string(), "must be 0.01-0.3 m");
        }
        if let Some(f) = self.force_limit
            && !(1.0..=1000.0).contains(&f)
        {
            return bad("force_limit", f.to_string(), "must be 1-1000 N");
        }
        if !(self.open_value.is_finite() && self.closed_value.is_finite()) || self.open_value == self.closed_value {
            return bad(
                "open_value",
                format!("{} (closed_value {})", self.open_value, self.closed_value),
                "must be finite and differ from closed_value",
            );
        }
        let norm = |v: &[Real; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        for (field, v) in [("approach_axis", &self.approach_axis), ("closing_axis", &self.closing_axis)] {
            if !(norm(v) > 1e-9 && norm(v).is_finite()) {
                return bad(field, format!("{v:?}"), "must be a non-zero finite vector");
            }
        }
        let (a, c) = (&self.approach_axis, &self.closing_axis);
        let dot = (a[0] * c[0] + a[1] * c[1] + a[2] * c[2]) / (norm(a) * norm(c));
        if dot.abs() > 1e-6 {
            return bad("closing_axis", format!("{c:?}"), "must be perpendicular to approach_axis");
        }
        if self.tcp_xyz.iter().any(|x| !x.is_finite()) {
            return bad("tcp_xyz", format!("{:?}", self.tcp_xyz), "must be finite");
        }
        Ok(())
    }
}
