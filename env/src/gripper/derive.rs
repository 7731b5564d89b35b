//! A manifest derived from a URDF alone: the hand found, then every value measured by forward
//! kinematics on the collision geometry, each written with how it was found.

use std::collections::BTreeMap;
use std::path::Path;

use super::gripper_model::Parts;
use super::hand::{Hand, find_hand, hand_robot};
use super::measure::{Pads, centroid, link_points};
use super::urdf_import::{Packages, Tree, tree};
use super::urdf_source::UrdfSource;
use super::{GripperError, GripperManifest, GripperModel};
use crate::math::{Isometry3, Point3, Real, Translation3, UnitQuaternion, Vector3};

/// An axis within this angle of one of the palm frame's axes is taken to be that axis, rad:
/// URDF authors align grippers with their frames, and measured axes carry mesh noise of 1-3°.
pub const AXIS_SNAP: Real = 0.175;

/// Grip force written when the URDF's effort does not give a plausible one, N: the 40 N of the
/// peers' can-grasp spec. pybullet-grasper's Robotiq (effort 1000 N·m) lifted 0.89 of the
/// standard cans at 40 N, 0.67 at 60 N and 0.41 at 120 N: a stiffer squeeze makes the
/// open-tree linkage chatter.
pub const DEFAULT_GRIP_FORCE: Real = 40.0;

/// Grip forces a URDF effort may give, N. Real parallel grippers squeeze 20-235 N; URDFs that
/// say 1000 N·m mean "no limit".
pub const PLAUSIBLE_GRIP_FORCE: (Real, Real) = (5.0, 300.0);

/// How far behind the fingertips the derived TCP sits, m. The shipped manifests put it 0.9-1.5 cm
/// behind the tips; pybullet-grasper's Robotiq lifted 0.57 of the standard cans at 1 cm and
/// 0.67 at 1.5 cm (where the pads close on the can rather than on its rim).
pub const TCP_TIP_INSET: Real = 0.015;

/// Values given instead of derived ones (`grippers import --max-width ...`).
#[derive(Clone, Debug, Default)]
pub struct ManifestOverrides {
    /// The gripper's name.
    pub name: Option<String>,
    /// TCP position in the hand root's frame, m.
    pub tcp_xyz: Option<[Real; 3]>,
    /// Approach axis in the hand root's frame.
    pub approach_axis: Option<[Real; 3]>,
    /// Closing axis in the hand root's frame.
    pub closing_axis: Option<[Real; 3]>,
    /// Drive value fully open.
    pub open_value: Option<Real>,
    /// Drive value fully closed.
    pub closed_value: Option<Real>,
    /// Opening, m.
    pub max_width: Option<Real>,
    /// Grip force per pad, N.
    pub force_limit: Option<Real>,
    /// The two fingertip links.
    pub finger_links: Option<[String; 2]>,
}

/// What [`derive_manifest`] found.
#[derive(Clone, Debug)]
pub struct Derived {
    /// The manifest, with `derivation` filled in.
    pub manifest: GripperManifest,
    /// The URDF cut to the hand.
    pub robot: urdf_rs::Robot,
    /// Where the hand is.
    pub hand: Hand,
    /// The gripper loaded with the manifest (so every value is consistent).
    pub model: GripperModel,
    /// Each collision mesh URI and the file it resolved to.
    pub meshes: Vec<(String, std::path::PathBuf)>,
    /// What was said on the way (skipped elements, other hands, the arm left out).
    pub notes: Vec<String>,
}

fn fmt3(v: &Vector3) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z)
}

/// `v` turned onto the nearest palm axis when within [`AXIS_SNAP`] of it.
fn snap(v: Vector3) -> (Vector3, bool) {
    let v = v.normalize();
    let k = v.iamax();
    let mut axis = Vector3::zeros();
    axis[k] = v[k].signum();
    if v.dot(&axis).clamp(-1.0, 1.0).acos() <= AXIS_SNAP { (axis, true) } else { (v, false) }
}

/// The unit eigenvector of the largest eigenvalue of `Σ d dᵀ`: the main direction of `ds`.
fn main_direction(ds: &[Vector3]) -> Option<Vector3> {
    let m: nalgebra::Matrix3<Real> = ds.iter().map(|d| d * d.transpose()).sum();
    let e = m.symmetric_eigen();
    let k = e.eigenvalues.iamax();
    (e.eigenvalues[k] > 1e-12).then(|| e.eigenvectors.column(k).into_owned())
}

/// Derives a manifest for the URDF at `path` (its hand at or below `root`), with `overrides`.
pub fn derive_manifest(
    path: &Path,
    root: Option<&str>,
    packages: &Packages,
    overrides: &ManifestOverrides,
) -> Result<Derived, GripperError> {
    let source = UrdfSource::read(path)?;
    let mut notes = source.notes;
    let hand = find_hand(path, &source.robot, root)?;
    if !hand.others.is_empty() {
        notes.push(format!(
            "the URDF holds {} hands; used the one below {} (others below {}; choose with --root)",
            hand.others.len() + 1,
            hand.root,
            hand.others.join(", ")
        ));
    }
    let robot = hand_robot(&source.robot, &hand);
    if let Some((joint, multiplier)) = &hand.coupled {
        notes.push(format!(
            "joints {} and {joint} move the two fingers with no <mimic> between them: {joint} now mimics {} with multiplier {multiplier}",
            hand.drive, hand.drive
        ));
    }
    if robot.links.len() < source.robot.links.len() {
        notes.push(format!(
            "used the hand below link {}: {} of the URDF's {} links",
            hand.root,
            robot.links.len(),
            source.robot.links.len()
        ));
    }
    let t = tree(path, &robot, packages, &hand.drive, "drive_joint")?;
    let mut how: BTreeMap<String, String> = BTreeMap::new();
    let refuse = |field: &'static str, value: String, reason: String| GripperError::BadManifest {
        path: path.into(),
        field,
        value,
        reason,
    };
    let drive = &t.joints[t.drive];
    let [lo, hi] = drive.limits;
    let palm_poses = |q: Real| super::chain_poses(t.links.len(), &t.joints, Isometry3::identity(), q);
    let (at_lo, at_hi) = (palm_poses(lo), palm_poses(hi));

    // Closing: the main direction in which the moving bodies travel between the limits.
    let moving: Vec<usize> = (1..t.links.len()).filter(|&b| !t.links[b].shapes.is_empty()).collect();
    let travel: Vec<Vector3> = moving
        .iter()
        .map(|&b| centroid(&link_points(&t.links[b], &at_hi[b])) - centroid(&link_points(&t.links[b], &at_lo[b])))
        .collect();
    let closing0 = main_direction(&travel).ok_or_else(|| {
        refuse("closing_axis", "none".into(), format!("no finger moves between joint {}'s limits", drive.name))
    })?;
    let palm = centroid(&link_points(&t.links[0], &at_lo[0]));
    let centres: Vec<Point3> = moving.iter().map(|&b| centroid(&link_points(&t.links[b], &at_lo[b]))).collect();
    let mid = centroid(&centres);
    let reach = mid - palm;
    let approach0 = (reach - closing0 * reach.dot(&closing0)).normalize();

    // Fingertips: on each side of the middle, the body that reaches furthest along the approach.
    let finger_links = match &overrides.finger_links {
        Some(f) => f.clone(),
        None => {
            let mut best: [Option<(Real, usize)>; 2] = [None, None];
            for (&b, c) in moving.iter().zip(&centres) {
                let side = usize::from((c - mid).dot(&closing0) < 0.0);
                let far = link_points(&t.links[b], &at_lo[b])
                    .iter()
                    .map(|p| p.coords.dot(&approach0))
                    .fold(Real::NEG_INFINITY, Real::max);
                if best[side].is_none_or(|(f, _)| far > f + 1e-6) {
                    best[side] = Some((far, b));
                }
            }
            let [Some((_, a)), Some((_, b))] = best else {
                return Err(refuse(
                    "finger_links",
                    "none".into(),
                    "found moving bodies on one side only: the fingers must close towards each other".into(),
                ));
            };
            how.insert(
                "finger_links".into(),
                "on each side of the hand, the moving body that reaches furthest along the approach".into(),
            );
            [t.links[a].name.clone(), t.links[b].name.clone()]
        }
    };
    let body_of = |name: &str| {
        t.placed
            .get(name)
            .map(|(b, _)| *b)
            .filter(|&b| b != 0)
            .ok_or_else(|| refuse("finger_links", name.into(), "no moving link of that name in the hand".into()))
    };
    let fingers = [body_of(&finger_links[0])?, body_of(&finger_links[1])?];

    // Open and closed: the limit at which the pads are further apart.
    let (p_lo, p_hi) = (
        Pads::measure(&t.links, &at_lo, fingers, &closing0, &approach0),
        Pads::measure(&t.links, &at_hi, fingers, &closing0, &approach0),
    );
    let (mut open_value, mut closed_value) = if p_hi.gap() >= p_lo.gap() { (hi, lo) } else { (lo, hi) };
    how.insert(
        "open_value".into(),
        format!(
            "the limit of joint {} at which the pads are further apart ({:.4} m against {:.4} m)",
            drive.name,
            p_hi.gap().max(p_lo.gap()),
            p_hi.gap().min(p_lo.gap())
        ),
    );
    how.insert("closed_value".into(), format!("the other limit of joint {}", drive.name));
    if let Some(v) = overrides.open_value {
        open_value = v;
    }
    if let Some(v) = overrides.closed_value {
        closed_value = v;
    }
    let (at_open, at_closed) = (palm_poses(open_value), palm_poses(closed_value));
    let (po, pc) = (
        Pads::measure(&t.links, &at_open, fingers, &closing0, &approach0),
        Pads::measure(&t.links, &at_closed, fingers, &closing0, &approach0),
    );
    let motion = (po.centroid[0] - po.centroid[1]) - (pc.centroid[0] - pc.centroid[1]);
    let (closing, snapped_c) = snap(motion);
    how.insert(
        "closing_axis".into(),
        format!(
            "the direction in which the pads' centroids close, {}{}",
            fmt3(&motion.normalize()),
            if snapped_c { ", taken as the nearest axis of the hand's frame" } else { "" }
        ),
    );
    let closing = overrides.closing_axis.map(Vector3::from).map(|v| v.normalize()).unwrap_or(closing);
    let pads_mid = (po.centroid[0].coords + po.centroid[1].coords) / 2.0;
    let ahead = pads_mid - palm.coords;
    let ahead = ahead - closing * ahead.dot(&closing);
    let (approach, snapped_a) = snap(ahead);
    let approach = if snapped_a { approach - closing * approach.dot(&closing) } else { approach }.normalize();
    how.insert(
        "approach_axis".into(),
        format!(
            "from the palm's centroid to the pads', across the closing axis, {}{}",
            fmt3(&ahead.normalize()),
            if snapped_a { ", taken as the nearest axis of the hand's frame" } else { "" }
        ),
    );
    let approach = overrides.approach_axis.map(Vector3::from).map(|v| v.normalize()).unwrap_or(approach);

    // Measure in the grasp axes (origin at the palm's frame) to place the TCP and the opening.
    let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[
        closing,
        approach.cross(&closing),
        approach,
    ]));
    let frame = Isometry3::from_parts(Translation3::identity(), rot);
    let in_axes: Vec<Isometry3> = at_open.iter().map(|p| frame.inverse() * p).collect();
    let pads = Pads::measure(&t.links, &in_axes, fingers, &Vector3::x(), &Vector3::z());
    let [d_lo, d_hi] = pads.distal;
    let tcp_axes =
        Vector3::new((pads.inner[0] + pads.inner[1]) / 2.0, (d_lo.y + d_hi.y) / 2.0, pads.tip - TCP_TIP_INSET);
    let tcp = overrides.tcp_xyz.map(Vector3::from).unwrap_or(rot * tcp_axes);
    how.insert(
        "tcp_xyz".into(),
        format!(
            "midway between the pads' inner faces, {TCP_TIP_INSET} m behind the fingertips ({:.4} m from the hand's origin along the approach)",
            pads.tip
        ),
    );
    let max_width = overrides.max_width.unwrap_or(pads.gap());
    how.insert(
        "max_width".into(),
        format!("the gap between the pads' contact faces at open_value, {:.4} m", pads.gap()),
    );
    how.insert("drive_joint".into(), format!("the joint that the other {} finger joints mimic", hand.joints.len() - 1));
    how.insert("tcp_link".into(), "the hand's root link".into());

    let name = overrides.name.clone().unwrap_or_else(|| {
        let n = if robot.name.trim().is_empty() {
            path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "gripper".into())
        } else {
            robot.name.clone()
        };
        n.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect()
    });
    let mut manifest = GripperManifest {
        name,
        tcp_link: hand.root.clone(),
        tcp_xyz: tcp.into(),
        approach_axis: approach.into(),
        closing_axis: closing.into(),
        drive_joint: hand.drive.clone(),
        open_value,
        closed_value,
        max_width,
        force_limit: None,
        finger_links,
        derivation: BTreeMap::new(),
    };
    for (field, given) in [
        ("name", overrides.name.is_some()),
        ("tcp_xyz", overrides.tcp_xyz.is_some()),
        ("approach_axis", overrides.approach_axis.is_some()),
        ("closing_axis", overrides.closing_axis.is_some()),
        ("open_value", overrides.open_value.is_some()),
        ("closed_value", overrides.closed_value.is_some()),
        ("max_width", overrides.max_width.is_some()),
        ("finger_links", overrides.finger_links.is_some()),
    ] {
        if given {
            how.insert(field.into(), "given on the command line".into());
        }
    }
    manifest.validate(path)?;
    let model = assemble(path, &t, &manifest, fingers)?;
    // Force: the URDF's effort through the drive's lever when plausible, else the default.
    let force = match overrides.force_limit {
        Some(f) => {
            how.insert("force_limit".into(), "given on the command line".into());
            f
        }
        None => {
            let (raw, from) = super::effort_force(&model);
            let (lo, hi) = PLAUSIBLE_GRIP_FORCE;
            if (lo..=hi).contains(&raw) {
                how.insert("force_limit".into(), from);
                raw
            } else {
                how.insert(
                    "force_limit".into(),
                    format!(
                        "{from} gives {raw:.0} N, outside a real gripper's {lo}-{hi} N: the default {DEFAULT_GRIP_FORCE} N (set --force)"
                    ),
                );
                DEFAULT_GRIP_FORCE
            }
        }
    };
    manifest.force_limit = Some(force);
    how.insert(
        "finger_depth".into(),
        format!("{:.4} m from the TCP back to the palm (not a manifest field)", model.finger_depth()),
    );
    manifest.derivation = how;
    let model = assemble(path, &t, &manifest, fingers)?;
    Ok(Derived { manifest, robot, hand, model, meshes: t.meshes.clone(), notes })
}

fn assemble(path: &Path, t: &Tree, m: &GripperManifest, fingers: [usize; 2]) -> Result<GripperModel, GripperError> {
    let tcp = m.grasp_frame();
    let parts = Parts {
        links: t.links.clone(),
        joints: t.joints.clone(),
        drive: t.drive,
        fingers,
        tcp_link_offset: Isometry3::identity(),
        tcp,
        notes: Vec::new(),
    };
    GripperModel::assemble(parts, m.clone(), path)
}
