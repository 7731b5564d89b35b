//! `r2s2r.sim`: grasp trials in rapier and the peers' can-grasp benchmark.

use std::path::PathBuf;

use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::math::Point3;
use r2s2r_env::scene::load_scene;
use r2s2r_env::sim::{
    CanGraspVariant, Grasp, GraspConfig, can_grasp_trial_bench, cloud_collisions as run_cloud_collisions,
    simulate_grasp as run_trial,
};

use crate::detach::run;
use crate::error::Error;

/// Runs one grasp trial on a saved scene and returns its outcome as JSON.
///
/// Args:
///     scene_path: a scene JSON file.
///     urdf, manifest: the gripper's URDF and manifest.json.
///     package_root: folder that resolves package:// URIs (or None).
///     pose: the grasp frame as 16 floats, a row-major 4x4 matrix (metres).
///     width: opening, m.
///     target: index of the target object in the scene.
///     seed: planner noise seed.
///     config_json: GraspConfig fields as a JSON object ("{}" for the defaults).
///
/// Returns:
///     str: the Outcome as JSON (is_success, failure_reason, width, ...).
#[pyfunction]
#[pyo3(signature = (scene_path, urdf, manifest, package_root, pose, width, target, seed, config_json="{}"))]
#[allow(clippy::too_many_arguments)]
fn simulate_grasp(
    py: Python<'_>,
    scene_path: PathBuf,
    urdf: PathBuf,
    manifest: PathBuf,
    package_root: Option<PathBuf>,
    pose: Vec<f64>,
    width: f64,
    target: usize,
    seed: u64,
    config_json: &str,
) -> PyResult<String> {
    let config: GraspConfig = serde_json::from_str(config_json).map_err(|e| Error::Argument(format!("config: {e}")))?;
    run(py, move || {
        let grasp = Grasp::from_row_major(&pose, width)?;
        let scene = load_scene(&scene_path)?;
        let gripper = GripperModel::load(&urdf, &manifest, package_root.as_deref())?;
        let out = run_trial(&scene, &gripper, &grasp, target, seed, &config)?;
        Ok(serde_json::to_string(&out).expect("outcome serialises"))
    })
}

/// For each grasp, whether the pre-shaped gripper passes through at least `min_points` observed
/// points at the grasp pose or on its approach: the collision filter of a planner that sees only
/// the depth cloud.
///
/// Args:
///     urdf, manifest, package_root: the gripper.
///     poses: G grasp frames, each 16 floats (row-major 4x4).
///     widths: G openings, m.
///     points: (N, 3) float64 observed cloud, world frame, m.
///     min_points: points inside that count as a collision.
///     config_json: GraspConfig fields (width_margin, pregrasp_distance).
#[pyfunction]
#[pyo3(signature = (urdf, manifest, package_root, poses, widths, points, min_points=3, config_json="{}"))]
#[allow(clippy::too_many_arguments)]
fn cloud_collisions(
    py: Python<'_>,
    urdf: PathBuf,
    manifest: PathBuf,
    package_root: Option<PathBuf>,
    poses: Vec<Vec<f64>>,
    widths: Vec<f64>,
    points: PyReadonlyArray2<f64>,
    min_points: usize,
    config_json: &str,
) -> PyResult<Vec<bool>> {
    let config: GraspConfig = serde_json::from_str(config_json).map_err(|e| Error::Argument(format!("config: {e}")))?;
    if poses.len() != widths.len() {
        return Err(Error::Argument(format!("poses, widths: {} poses for {} widths", poses.len(), widths.len())).into());
    }
    let a = points.as_array();
    if a.ncols() != 3 {
        return Err(Error::Argument(format!("points: shape {:?}, expected (N, 3)", a.shape())).into());
    }
    let cloud: Vec<Point3> = a.rows().into_iter().map(|r| Point3::new(r[0], r[1], r[2])).collect();
    run(py, move || {
        let grasps = poses
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (p, &w))| Grasp::from_row_major(p, w).map_err(|e| Error::Argument(format!("poses[{i}]: {e}"))))
            .collect::<Result<Vec<_>, _>>()?;
        let gripper = GripperModel::load(&urdf, &manifest, package_root.as_deref())?;
        config.validate()?;
        Ok(run_cloud_collisions(&gripper, &config, &grasps, &cloud, min_points))
    })
}

/// Runs the peers' standard can-grasp trial and returns its JSON lines.
///
/// Args:
///     variant: "single", "clutter" or "both".
///     trials, warmup: timed and untimed trials per variant.
///     label: the configuration name in the JSON line.
///
/// Returns:
///     list[str]: one JSON line (the shape of shared/bench/peers/grasp_spec.py).
#[pyfunction]
#[pyo3(signature = (variant="both", trials=20, warmup=3, label="default"))]
fn bench_can_grasp(py: Python<'_>, variant: &str, trials: usize, warmup: usize, label: &str) -> PyResult<Vec<String>> {
    let variant: CanGraspVariant = variant.parse().map_err(Error::Argument)?;
    let label = label.to_string();
    run(py, move || Ok(can_grasp_trial_bench(variant, trials, warmup, &label)))
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(bench_can_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(cloud_collisions, m)?)?;
    Ok(())
}
