use std::path::Path;

use rapier3d::prelude::{MassProperties, SharedShape};

use super::{GripperError, GripperManifest};
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion, Vector3, to_glam_pose};

/// Density given to links without an `<inertial>`, kg/m³ (that of a light plastic finger).
pub const DEFAULT_DENSITY: Real = 1000.0;

/// The kind of a moving joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Translation along the axis, m.
    Prismatic,
    /// Rotation about the axis, rad.
    Revolute,
}

/// One rigid body of the gripper: a URDF link with every link fixed to it merged in.
#[derive(Clone, Debug)]
pub struct GripperLink {
    /// Name of the URDF link that heads the merged group.
    pub name: String,
    /// Names of every URDF link merged into this body (the head first).
    pub merged: Vec<String>,
    /// Collision shapes, each with its pose in this link's frame.
    pub shapes: Vec<(Isometry3, SharedShape)>,
    /// Mass, centre of mass and inertia in this link's frame.
    pub mass_properties: MassProperties,
}

/// A moving joint between two [`GripperLink`]s, coupled to the drive joint.
#[derive(Clone, Debug)]
pub struct GripperJoint {
    /// The URDF joint name.
    pub name: String,
    /// Prismatic or revolute.
    pub kind: JointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Joint frame in the parent link's frame (the child's frame at joint value 0).
    pub origin: Isometry3,
    /// Unit axis in the joint frame.
    pub axis: nalgebra::Unit<Vector3>,
    /// Lower and upper limits, m or rad.
    pub limits: [Real; 2],
    /// The URDF's `<limit effort>`: force (N) or torque (N·m). Used only when the manifest gives
    /// no grip force.
    pub effort: Real,
    /// The motor's force (N) or torque (N·m) cap in simulation: the grip force at the pads
    /// through this joint's lever (see [`GripperModel::grip_force`]).
    pub motor_cap: Real,
    /// Joint value = `coupling.0 × drive value + coupling.1` (mimic, resolved to the drive).
    pub coupling: (Real, Real),
}

impl GripperJoint {
    /// This joint's value when the drive joint is at `q` (its coupling applied).
    pub fn value(&self, q: Real) -> Real {
        self.coupling.0 * q + self.coupling.1
    }

    /// The child's pose relative to the joint frame at joint value `q`.
    pub fn motion(&self, q: Real) -> Isometry3 {
        match self.kind {
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(self.axis.into_inner() * q), UnitQuaternion::identity())
            }
            JointKind::Revolute => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&self.axis, q))
            }
        }
    }
}

/// The URDF and manifest of a gripper given as a folder (holding exactly one `*.urdf` and a
/// `manifest.json`) or as a URDF file (with `manifest.json` beside it).
pub fn gripper_files(path: &Path) -> Result<(std::path::PathBuf, std::path::PathBuf), GripperError> {
    let io = |source| GripperError::Io { path: path.into(), source };
    let (urdf, dir) = if path.is_dir() {
        let mut urdfs: Vec<std::path::PathBuf> = std::fs::read_dir(path)
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf")))
            .collect();
        urdfs.sort();
        match urdfs.len() {
            1 => (urdfs.remove(0), path.to_path_buf()),
            n => {
                let names: Vec<String> =
                    urdfs.iter().map(|u| u.file_name().unwrap_or_default().to_string_lossy().into_owned()).collect();
                return Err(GripperError::BadElement {
                    path: path.into(),
                    element: "gripper folder".into(),
                    value: format!("{n} URDF files {names:?}"),
                    reason: "a gripper folder holds exactly one *.urdf; pass the URDF file itself to choose".into(),
                });
            }
        }
    } else if path.is_file() {
        (path.to_path_buf(), path.parent().map(Path::to_path_buf).unwrap_or_default())
    } else {
        return Err(io(std::io::Error::new(std::io::ErrorKind::NotFound, "no gripper folder or URDF file here")));
    };
    let manifest = dir.join("manifest.json");
    // Anything there (a FIFO, a folder) is left to the manifest reader, which says what it is.
    if !manifest.exists() && !manifest.is_symlink() {
        return Err(GripperError::Io {
            path: manifest,
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("no manifest beside {} (make one with `r2s2r grippers import`)", urdf.display()),
            ),
        });
    }
    Ok((urdf, manifest))
}

/// A gripper's kinematic tree before its manifest is applied, as the URDF importer builds it.
#[derive(Clone, Debug)]
pub(super) struct Parts {
    pub links: Vec<GripperLink>,
    pub joints: Vec<GripperJoint>,
    pub drive: usize,
    pub fingers: [usize; 2],
    pub tcp_link_offset: Isometry3,
    pub tcp: Isometry3,
    pub notes: Vec<String>,
}

/// Every link's pose at drive value `q`, the palm (link 0) at `base`; `joints` parents first.
pub fn chain_poses(links: usize, joints: &[GripperJoint], base: Isometry3, q: Real) -> Vec<Isometry3> {
    let mut poses = vec![Isometry3::identity(); links];
    poses[0] = base;
    for j in joints {
        poses[j.child] = poses[j.parent] * j.origin * j.motion(j.value(q));
    }
    poses
}

/// A gripper ready to simulate: rigid links in a tree, with every moving joint coupled to one
/// drive joint, and its grasp frame.
///
/// # Example
/// ```no_run
/// # use r2s2r_env::gripper::GripperModel;
/// # use std::path::Path;
/// let g = GripperModel::load(
///     Path::new("scenes/grippers/panda/panda_hand.urdf"),
///     Path::new("scenes/grippers/panda/manifest.json"),
///     None,
/// ).unwrap();
/// assert!((g.manifest.max_width - 0.08).abs() < 1e-9);
/// ```
#[derive(Clone, Debug)]
pub struct GripperModel {
    /// The manifest it was loaded with.
    pub manifest: GripperManifest,
    /// The links; `links[0]` is the palm (the URDF root), parents come before children.
    pub links: Vec<GripperLink>,
    /// The moving joints, parents before children.
    pub joints: Vec<GripperJoint>,
    /// Index of the drive joint in `joints`.
    pub drive: usize,
    /// Indices of the two fingertip links.
    pub fingers: [usize; 2],
    /// The grasp frame (TCP) in the palm frame.
    pub tcp: Isometry3,
    /// The TCP link's pose in the palm frame (the manifest's `tcp_xyz` and axes are in it).
    pub tcp_link_offset: Isometry3,
    /// Grip force per finger at the pads, N: the manifest's `force_limit`, or when it is silent
    /// the drive joint's URDF effort through its lever.
    pub grip_force: Real,
    /// What loading had to say: skipped URDF elements, the arm cut away, a force taken from the
    /// URDF's effort. Empty for a gripper that needed nothing.
    pub notes: Vec<String>,
    /// SHA-256 (hex) of the files it was loaded from: the URDF, the manifest and every collision
    /// mesh, in order. Keys of resumable runs include it, so an edited file is never resumed.
    pub files_digest: String,
    /// `(drive value, width)` samples from closed to open, width increasing.
    width_table: Vec<(Real, Real)>,
}

impl GripperModel {
    /// Loads a URDF and its manifest. `package_root` resolves `package://NAME/...` URIs, first as
    /// `root/NAME/...` and then as `root/...`; without it they resolve against the URDF's folder.
    pub fn load(
        urdf_path: &Path,
        manifest_path: &Path,
        package_root: Option<&Path>,
    ) -> Result<GripperModel, GripperError> {
        let manifest = GripperManifest::load(manifest_path)?;
        super::urdf_import::import(urdf_path, manifest, manifest_path, package_root)
    }

    /// [`Self::load`] of URDF `text` as if read from `urdf_path` (which names it in errors and
    /// whose folder resolves mesh files), with a loaded `manifest`.
    pub fn from_urdf_text(
        urdf_path: &Path,
        text: &str,
        manifest: GripperManifest,
        manifest_path: &Path,
        package_root: Option<&Path>,
    ) -> Result<GripperModel, GripperError> {
        let source = super::urdf_source::UrdfSource::parse(urdf_path, text)?;
        super::urdf_import::import_source(urdf_path, source, manifest, manifest_path, package_root)
    }

    /// Builds the model from its parts, checks the manifest against the geometry (`manifest_path`
    /// names it in errors) and sets the motors' caps by the force rule.
    pub(super) fn assemble(
        parts: Parts,
        manifest: GripperManifest,
        manifest_path: &Path,
    ) -> Result<GripperModel, GripperError> {
        let Parts { links, joints, drive, fingers, tcp_link_offset, tcp, notes } = parts;
        let mut g = GripperModel {
            manifest,
            links,
            joints,
            drive,
            fingers,
            tcp,
            tcp_link_offset,
            grip_force: 0.0,
            notes,
            files_digest: String::new(),
            width_table: Vec::new(),
        };
        super::validate::check_geometry(&g, manifest_path)?;
        g.width_table = g.sample_widths(manifest_path)?;
        let (force, said) = super::force::grip_force(&g);
        g.notes.extend(said);
        g.grip_force = force;
        let caps = super::force::motor_caps(&g, force);
        for (j, cap) in g.joints.iter_mut().zip(caps) {
            j.motor_cap = cap;
        }
        Ok(g)
    }

    /// Every link's pose in the grasp frame at drive value `q`.
    pub fn link_poses(&self, q: Real) -> Vec<Isometry3> {
        chain_poses(self.links.len(), &self.joints, self.tcp.inverse(), q)
    }

    /// How far the fingers reach in front of the palm, m: the distance along the approach from
    /// the TCP back to the palm's nearest collision shape (VGN's `finger_depth`, 5 cm for the
    /// Panda). Grasps deeper than this push the palm into the object.
    pub fn finger_depth(&self) -> Real {
        let palm = self.tcp.inverse();
        let front = self.links[0]
            .shapes
            .iter()
            .map(|(at, s)| s.compute_aabb(&to_glam_pose(&(palm * at))).maxs.z as Real)
            .fold(Real::NEG_INFINITY, Real::max);
        if front.is_finite() { (-front).max(0.0) } else { 0.0 }
    }

    /// The value of joint `j` when the drive joint is at `q`.
    pub fn joint_value(&self, j: &GripperJoint, q: Real) -> Real {
        j.value(q)
    }

    /// Drive value for an opening of `width` m, clamped to `[0, max_width]`.
    pub fn drive_for_width(&self, width: Real) -> Real {
        let t = &self.width_table;
        let w = width.clamp(t[0].1, t[t.len() - 1].1);
        let k = t.windows(2).position(|p| w <= p[1].1).unwrap_or(t.len() - 2);
        let ((q0, w0), (q1, w1)) = (t[k], t[k + 1]);
        if w1 - w0 < 1e-12 { q0 } else { q0 + (q1 - q0) * (w - w0) / (w1 - w0) }
    }

    /// Opening, m, at drive value `q` (interpolated in the table sampled at load).
    pub fn width_for_drive(&self, q: Real) -> Real {
        let t = &self.width_table;
        let (qc, qo) = (t[0].0, t[t.len() - 1].0);
        let s = ((q - qc) / (qo - qc)).clamp(0.0, 1.0);
        let x = s * (t.len() - 1) as Real;
        let k = (x.floor() as usize).min(t.len() - 2);
        t[k].1 + (t[k + 1].1 - t[k].1) * (x - k as Real)
    }

    /// The pads' separation along grasp x follows the fingertip links' origins: a linkage
    /// whose pads stay parallel moves every pad point alike. Calibrated so open = max_width.
    fn sample_widths(&self, path: &Path) -> Result<Vec<(Real, Real)>, GripperError> {
        let (qc, qo) = (self.manifest.closed_value, self.manifest.open_value);
        let n = 64;
        let signed = |q: Real| {
            let p = self.link_poses(q);
            (p[self.fingers[0]].translation.vector - p[self.fingers[1]].translation.vector).x
        };
        // Signed by the open side, so that finger origins that pass each other (Baxter's, the
        // Panda of gym-ignition: both at the palm when closed) still give a growing separation.
        let side = signed(qo).signum();
        let sep = |q: Real| side * signed(q);
        let open = sep(qo);
        let mut table = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let q = qc + (qo - qc) * i as Real / n as Real;
            table.push((q, self.manifest.max_width - (open - sep(q))));
        }
        if table.windows(2).any(|w| w[1].1 < w[0].1 - 1e-9) || table[n].1 - table[0].1 < 1e-3 {
            return Err(GripperError::BadManifest {
                path: path.into(),
                field: "finger_links",
                value: format!("{:?}", self.manifest.finger_links),
                reason: format!(
                    "their separation along closing_axis must grow from closed_value to open_value (got {:.4} m .. {:.4} m)",
                    table[0].1, table[n].1
                ),
            });
        }
        Ok(table)
    }
}
