//! The gripper stages: import a manufacturer's URDF into a gripper folder, draw it, and check it
//! against the shipped gripper of the nearest size on standard can grasps and a labelling run.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::StageError;
use crate::grasp::{LabelConfig, RunControl, label_scene};
use crate::gripper::{GripperError, GripperModel, ManifestOverrides, Packages, derive_manifest};
use crate::io::OutputDir;
use crate::math::{Isometry3, Real, UnitQuaternion, Vector3};
use crate::objects::{CanShape, ObjectRecipe, Shape};
use crate::scene::{Scene, SceneObject, SceneSource, SettleParams, Table, load_scene, settle_scene};
use crate::sim::{Grasp, GraspConfig, simulate_grasps};

/// What `grippers import` wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripperImport {
    /// The gripper folder.
    pub out: String,
    /// The URDF written (the hand only, meshes relative).
    pub urdf: String,
    /// The manifest written.
    pub manifest: String,
    /// The gripper's name.
    pub name: String,
    /// The hand's root link.
    pub hand_root: String,
    /// The drive joint.
    pub drive_joint: String,
    /// Opening, m.
    pub max_width: Real,
    /// Grip force per pad, N.
    pub force: Real,
    /// Finger depth, m.
    pub finger_depth: Real,
    /// TCP in the hand root's frame, m.
    pub tcp_xyz: [Real; 3],
    /// Collision meshes copied.
    pub meshes: usize,
    /// How each derived value was found.
    pub derivation: BTreeMap<String, String>,
    /// What was said on the way.
    pub notes: Vec<String>,
}

/// Imports the URDF at `urdf` (its hand at or below `root`) into the folder `out`: the hand's
/// URDF with its collision meshes copied beside it and a derived `manifest.json`. A folder that
/// exists is replaced only when it is empty or an earlier import, unless `overwrite`.
pub fn import_gripper(
    urdf: &Path,
    out: &Path,
    overwrite: bool,
    root: Option<&str>,
    packages: &Packages,
    overrides: &ManifestOverrides,
) -> Result<GripperImport, StageError> {
    let out_dir = OutputDir::new(out, "grippers import").overwrite(overwrite).input(urdf);
    out_dir.check()?;
    let d = derive_manifest(urdf, root, packages, overrides)?;
    let mut robot = d.robot.clone();
    // Each mesh file gets one name in meshes/, the source's own unless two sources share it.
    let mut names: BTreeMap<String, String> = BTreeMap::new();
    let mut copies: Vec<(PathBuf, String)> = Vec::new();
    for (uri, file) in &d.meshes {
        let base = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "mesh".into());
        let base: String = base.chars().map(|c| if crate::io::is_name_char(c) { c } else { '_' }).collect();
        if let Some((_, n)) = copies.iter().find(|(f, _)| f == file) {
            names.insert(uri.clone(), n.clone());
            continue;
        }
        let name = if copies.iter().any(|(_, n)| *n == base) { format!("{}_{base}", copies.len()) } else { base };
        names.insert(uri.clone(), name.clone());
        copies.push((file.clone(), name));
    }
    for link in &mut robot.links {
        // Only the collision geometry is simulated; visuals would need their meshes too.
        link.visual.clear();
        for c in &mut link.collision {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &mut c.geometry
                && let Some(n) = names.get(filename.as_str())
            {
                *filename = format!("meshes/{n}");
            }
        }
    }
    let text = urdf_rs::write_to_string(&robot)
        .map_err(|e| GripperError::Parse { path: urdf.into(), message: format!("writing the hand's URDF: {e}") })?;
    let manifest_json = serde_json::to_string_pretty(&d.manifest).expect("a manifest serializes") + "\n";
    let urdf_name = format!("{}.urdf", d.manifest.name);
    let io_err = |e: std::io::Error| StageError::from(GripperError::Io { path: out.into(), source: e });
    out_dir.write(|tmp| -> Result<(), StageError> {
        std::fs::create_dir_all(tmp.join("meshes")).map_err(io_err)?;
        for (file, name) in &copies {
            std::fs::copy(file, tmp.join("meshes").join(name))
                .map_err(|source| GripperError::Io { path: file.clone(), source })?;
        }
        std::fs::write(tmp.join(&urdf_name), &text).map_err(io_err)?;
        std::fs::write(tmp.join("manifest.json"), &manifest_json).map_err(io_err)?;
        // What was written must load as written.
        GripperModel::load(&tmp.join(&urdf_name), &tmp.join("manifest.json"), None)?;
        Ok(())
    })?;
    let m = &d.manifest;
    Ok(GripperImport {
        out: out.display().to_string(),
        urdf: out.join(&urdf_name).display().to_string(),
        manifest: out.join("manifest.json").display().to_string(),
        name: m.name.clone(),
        hand_root: d.hand.root.clone(),
        drive_joint: m.drive_joint.clone(),
        max_width: m.max_width,
        force: d.model.grip_force,
        finger_depth: d.model.finger_depth(),
        tcp_xyz: m.tcp_xyz,
        meshes: copies.len(),
        derivation: m.derivation.clone(),
        notes: d.notes.iter().chain(&d.model.notes).cloned().collect(),
    })
}

/// One gripper's figures in a check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripperFigures {
    /// The gripper's name.
    pub name: String,
    /// Opening, m.
    pub max_width: Real,
    /// Grip force per pad, N.
    pub force: Real,
    /// Finger depth (TCP to palm), m.
    pub finger_depth: Real,
    /// Share of the standard can grasps that lifted the can.
    pub success: Real,
    /// Can-grasp trials run.
    pub trials: usize,
    /// Can-grasp trials by outcome (`success` or the failure reason).
    pub can_outcomes: BTreeMap<String, usize>,
    /// Positive candidates of the labelling run.
    pub positives: usize,
    /// Candidates labelled.
    pub candidates: usize,
    /// Label trials by outcome.
    pub reasons: BTreeMap<String, usize>,
}

/// What `grippers check` found: the gripper beside the shipped one of the nearest size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripperCheck {
    /// The gripper checked.
    pub gripper: GripperFigures,
    /// The shipped gripper it is compared with.
    pub reference: GripperFigures,
    /// The scene labelled.
    pub scene: String,
}

/// Can radii of the standard can grasps, m: a tuna tin to a wide tin, all within an 8 cm grip.
const CAN_RADII: [Real; 3] = [0.025, 0.03, 0.034];
/// Can height, m (the peers' can-grasp spec: 12 cm).
const CAN_HEIGHT: Real = 0.12;
/// Noisy repeats of each standard grasp (the label trials' planner noise).
const CAN_SEEDS: u64 = 3;
/// Candidates of the check's labelling run: 60 label a scene in about 20 s on 2 cores.
pub const CHECK_CANDIDATES: usize = 60;

/// The can alone (`ring` false) or among five cans on a 16 cm ring with a corridor along −y.
fn can_scene(radius: Real, ring: bool) -> Result<Scene, StageError> {
    let can = |id: String, r: Real, h: Real| -> Result<Arc<crate::objects::ObjectModel>, StageError> {
        let recipe = ObjectRecipe {
            id,
            shape: Shape::Can(CanShape { radius: r, height: h, bevel: 0.003 }),
            density: 600.0,
            friction: 0.8,
        };
        Ok(Arc::new(recipe.build()?))
    };
    let mut objects = vec![SceneObject { pose: Isometry3::identity(), model: can("can".into(), radius, CAN_HEIGHT)? }];
    if ring {
        for (k, deg) in [30.0f64, 90.0, 150.0, 210.0, 330.0].iter().enumerate() {
            let a = deg.to_radians();
            objects.push(SceneObject {
                pose: Isometry3::translation(0.16 * a.cos(), 0.16 * a.sin(), 0.0),
                model: can(format!("n{k}"), 0.03, 0.1 + 0.01 * k as Real)?,
            });
        }
    }
    let mut scene =
        Scene { id: "can_grasp".into(), source: SceneSource::GroundTruth, seed: 0, table: Table::default(), objects };
    settle_scene(&mut scene, &SettleParams::default()).map_err(|reason| StageError::Argument {
        field: "can scene",
        value: format!("radius {radius}"),
        reason,
    })?;
    Ok(scene)
}

/// The standard grasps of a can of height [`CAN_HEIGHT`] for `g`: top-down at four yaws, 3 cm
/// deep (or 60 % of the fingers when shorter), and from the side at mid-height, from `sides`
/// azimuths (deg; 0 = approaching along +y).
fn can_grasps(g: &GripperModel, sides: &[Real]) -> Vec<Grasp> {
    let width = g.manifest.max_width;
    let depth = 0.03f64.min(0.6 * g.finger_depth());
    let mut out = Vec::new();
    for yaw in [0.0f64, 45.0, 90.0, 135.0] {
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        out.push(Grasp { pose: Isometry3::from_parts(Vector3::new(0.0, 0.0, CAN_HEIGHT - depth).into(), r), width });
    }
    for az in sides {
        // Columns: x = closing (world x), y = z × x, z = approach (world +y), turned by az.
        let side = nalgebra::Rotation3::from_basis_unchecked(&[Vector3::x(), -Vector3::z(), Vector3::y()]);
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), az.to_radians())
            * UnitQuaternion::from_rotation_matrix(&side);
        out.push(Grasp { pose: Isometry3::from_parts(Vector3::new(0.0, 0.0, CAN_HEIGHT / 2.0).into(), r), width });
    }
    out
}

/// The settled scenes of the standard trials, built once for every gripper checked: each can
/// size alone (side grasps from 4 azimuths) and in the ring (from the free corridor), and the
/// scene to label.
struct StandardScenes {
    /// `(can size index, scene, side-grasp azimuths in degrees)`.
    cans: Vec<(usize, Scene, &'static [Real])>,
    /// The scene of the labelling run.
    label: Scene,
}

impl StandardScenes {
    fn build(label: &Path) -> Result<StandardScenes, StageError> {
        let mut cans = Vec::new();
        for (k, &radius) in CAN_RADII.iter().enumerate() {
            for (ring, sides) in [(false, &[0.0, 90.0, 180.0, 270.0][..]), (true, &[0.0][..])] {
                cans.push((k, can_scene(radius, ring)?, sides));
            }
        }
        Ok(StandardScenes { cans, label: load_scene(label)? })
    }
}

/// Runs the standard can grasps and a labelling run of [`CHECK_CANDIDATES`] on `scene` for
/// `gripper`; `seed` fixes both.
pub fn gripper_figures(gripper: &GripperModel, scene: &Path, seed: u64) -> Result<GripperFigures, StageError> {
    figures(gripper, &StandardScenes::build(scene)?, scene, seed)
}

fn figures(
    gripper: &GripperModel,
    standard: &StandardScenes,
    scene: &Path,
    seed: u64,
) -> Result<GripperFigures, StageError> {
    let config = GraspConfig::default();
    let mut can_outcomes: BTreeMap<String, usize> = BTreeMap::new();
    for (k, s, sides) in &standard.cans {
        let tasks: Vec<(Grasp, usize, u64)> = can_grasps(gripper, sides)
            .iter()
            .flat_map(|g| (0..CAN_SEEDS).map(move |r| (*g, 0, seed + 100 * *k as u64 + r)))
            .collect();
        for o in simulate_grasps(s, gripper, &config, &tasks)? {
            *can_outcomes.entry(o.failure_reason.map_or("success", |r| r.name()).into()).or_default() += 1;
        }
    }
    let trials: usize = can_outcomes.values().sum();
    let lifted = can_outcomes.get("success").copied().unwrap_or(0);
    let label_config = LabelConfig { candidates: CHECK_CANDIDATES, ..LabelConfig::default() };
    let data = label_scene(&standard.label, gripper, &label_config, seed, None, &mut |_| RunControl::Continue)?;
    let report = super::LabelReport::new(&data, &label_config, scene, 0.0);
    Ok(GripperFigures {
        name: gripper.manifest.name.clone(),
        max_width: gripper.manifest.max_width,
        force: gripper.grip_force,
        finger_depth: gripper.finger_depth(),
        success: lifted as Real / trials.max(1) as Real,
        trials,
        can_outcomes,
        positives: report.positives,
        candidates: report.candidates,
        reasons: report.reasons,
    })
}

/// The index of the gripper in `references` nearest to `gripper` in opening.
pub fn nearest_reference(gripper: &GripperModel, references: &[GripperModel]) -> Option<usize> {
    let w = gripper.manifest.max_width;
    (0..references.len()).min_by(|&a, &b| {
        let (da, db) = ((references[a].manifest.max_width - w).abs(), (references[b].manifest.max_width - w).abs());
        da.total_cmp(&db)
    })
}

/// Checks `gripper` beside the nearest of `references` on `scene`.
pub fn check_gripper(
    gripper: &GripperModel,
    references: &[GripperModel],
    scene: &Path,
    seed: u64,
) -> Result<GripperCheck, StageError> {
    let k = nearest_reference(gripper, references).ok_or_else(|| StageError::Argument {
        field: "references",
        value: "[]".into(),
        reason: "no shipped gripper to compare with".into(),
    })?;
    let standard = StandardScenes::build(scene)?;
    Ok(GripperCheck {
        gripper: figures(gripper, &standard, scene, seed)?,
        reference: figures(&references[k], &standard, scene, seed)?,
        scene: scene.display().to_string(),
    })
}
