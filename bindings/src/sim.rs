//! `r2s2r.sim`: grasp trials in rapier and the peers' can-grasp benchmark.

use std::path::PathBuf;
use std::sync::Arc;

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
use crate::values::{py_of, value_class};

value_class!(
    /// How a grasp trial runs: pre-grasp distance, approach, squeeze, lift, shake, the collision
    /// rule (`allow_contact`), and the planner's noise (`planner`).
    PyGraspConfig(GraspConfig) as "GraspConfig", new: default
);

/// A gripper: a URDF, its manifest and the folder that resolves its `package://` URIs, loaded
/// and checked once. Pickles as its three paths.
#[pyclass(module = "r2s2r._r2s2r", name = "Gripper", frozen)]
pub struct PyGripper {
    /// The loaded model.
    pub model: Arc<GripperModel>,
    /// The URDF file.
    pub urdf: PathBuf,
    /// The manifest file.
    pub manifest: PathBuf,
    /// The folder of `package://` URIs.
    pub package_root: Option<PathBuf>,
}

/// What a gripper pickles as: its URDF, manifest and package root.
type GripperFiles = (PathBuf, PathBuf, Option<PathBuf>);

#[pymethods]
impl PyGripper {
    /// Loads the gripper of `urdf` with `manifest`; `package_root` resolves `package://` URIs.
    #[new]
    #[pyo3(signature = (urdf, manifest, package_root=None))]
    fn new(py: Python<'_>, urdf: PathBuf, manifest: PathBuf, package_root: Option<PathBuf>) -> PyResult<Self> {
        let (u, m, r) = (urdf.clone(), manifest.clone(), package_root.clone());
        let model = run(py, move || Ok(GripperModel::load(&u, &m, r.as_deref())?))?;
        Ok(PyGripper { model: Arc::new(model), urdf, manifest, package_root })
    }

    /// The gripper's name (its manifest's).
    #[getter]
    fn name(&self) -> String {
        self.model.manifest.name.clone()
    }

    /// The widest opening, m.
    #[getter]
    fn max_width(&self) -> f64 {
        self.model.manifest.max_width
    }

    /// Grip force per pad, N (the manifest's, or the URDF effort's when it is silent).
    #[getter]
    fn grip_force(&self) -> f64 {
        self.model.grip_force
    }

    /// How far the fingers reach in front of the palm, m.
    #[getter]
    fn finger_depth(&self) -> f64 {
        self.model.finger_depth()
    }

    /// What loading had to say: skipped URDF elements, the arm cut away, a force from the URDF.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.model.notes.clone()
    }

    /// The URDF file.
    #[getter]
    fn urdf(&self) -> PathBuf {
        self.urdf.clone()
    }

    /// The manifest file.
    #[getter]
    fn manifest(&self) -> PathBuf {
        self.manifest.clone()
    }

    /// The folder that resolves `package://` URIs, if any.
    #[getter]
    fn package_root(&self) -> Option<PathBuf> {
        self.package_root.clone()
    }

    fn __repr__(&self) -> String {
        format!("Gripper({:?}, {:?}, {:?})", self.urdf, self.manifest, self.package_root)
    }

    /// Runs one grasp trial of this gripper on a saved scene: the grasp frame `pose` (16 floats, a row-major 4x4
    /// matrix, metres; z approach, x closing), opening `width` (m), the index of the `target`
    /// object, the planner noise `seed` and the trial's `config`. Returns the outcome as a dict
    /// (`is_success`, `failure_reason`, the trial's measurements).
    #[pyo3(signature = (scene_path, pose, width, target, seed, config=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate_grasp(
        &self,
        py: Python<'_>,
        scene_path: PathBuf,
        pose: Vec<f64>,
        width: f64,
        target: usize,
        seed: u64,
        config: Option<PyRef<'_, PyGraspConfig>>,
    ) -> PyResult<Py<PyAny>> {
        let config = config.map(|c| c.0.clone()).unwrap_or_default();
        let model = self.model.clone();
        let out = run(py, move || {
            let grasp = Grasp::from_row_major(&pose, width)?;
            let scene = load_scene(&scene_path)?;
            let out = run_trial(&scene, &model, &grasp, target, seed, &config)?;
            serde_json::to_value(&out).map_err(|e| Error::Argument(format!("outcome: {e}")))
        })?;
        py_of(py, &out)
    }

    /// For each grasp, whether this gripper, pre-shaped, passes through at least `min_points` observed
    /// points at the grasp pose or on its approach: the collision filter of a planner that sees only
    /// the depth cloud. `poses`: G grasp frames, each 16 floats (row-major 4x4); `widths`: G
    /// openings, m; `points`: (N, 3) float64 observed cloud, world frame, m; `config`: the trial's
    /// `width_margin` and `pregrasp_distance`.
    #[pyo3(signature = (poses, widths, points, min_points, config=None))]
    fn cloud_collisions(
        &self,
        py: Python<'_>,
        poses: Vec<Vec<f64>>,
        widths: Vec<f64>,
        points: PyReadonlyArray2<f64>,
        min_points: usize,
        config: Option<PyRef<'_, PyGraspConfig>>,
    ) -> PyResult<Vec<bool>> {
        let config = config.map(|c| c.0.clone()).unwrap_or_default();
        if poses.len() != widths.len() {
            return Err(
                Error::Argument(format!("poses, widths: {} poses for {} widths", poses.len(), widths.len())).into()
            );
        }
        let a = points.as_array();
        if a.ncols() != 3 {
            return Err(Error::Argument(format!("points: shape {:?}, expected (N, 3)", a.shape())).into());
        }
        let cloud: Vec<Point3> = a.rows().into_iter().map(|r| Point3::new(r[0], r[1], r[2])).collect();
        let model = self.model.clone();
        run(py, move || {
            let grasps = poses
                .iter()
                .zip(&widths)
                .enumerate()
                .map(|(i, (p, &w))| {
                    Grasp::from_row_major(p, w).map_err(|e| Error::Argument(format!("poses[{i}]: {e}")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            config.validate()?;
            Ok(run_cloud_collisions(&model, &config, &grasps, &cloud, min_points))
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, GripperFiles)> {
        let g = slf.get();
        Ok((slf.get_type().into_any(), (g.urdf.clone(), g.manifest.clone(), g.package_root.clone())))
    }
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
    m.add_function(wrap_pyfunction!(bench_can_grasp, m)?)?;
    m.add_class::<PyGraspConfig>()?;
    m.add_class::<PyGripper>()?;
    Ok(())
}
