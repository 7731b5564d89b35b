//! `r2s2r.envs`: the Gymnasium env's core, a batch of [`GraspEnv`]s behind one Python object.
//! The single env is a batch of one; the native vector env steps the whole batch in parallel.

use std::path::PathBuf;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use r2s2r_env::env::{
    DEFAULT_RENDER_SIZE, EnvInfo, EnvObservation, EnvSettings, EpisodeLog, GraspEnv, ObsMode, PROTOCOL_VERSION,
    ResetOptions, SceneSet, StepResult, Workspace, encode_grasp, replay_many, reset_many, step_many,
};
use r2s2r_env::sim::Grasp;

use crate::detach::run;
use crate::error::Error;
use crate::sim::{PyGraspConfig, PyGripper};
use crate::values::py_of;

/// A batch of grasp envs over one scene set, sharing scenes, gripper and caches.
#[pyclass(module = "r2s2r._r2s2r", name = "GraspEnvs")]
pub struct PyGraspEnvs {
    envs: Vec<GraspEnv>,
}

fn array<'py, T: numpy::Element>(py: Python<'py>, shape: &[usize], data: Vec<T>) -> PyResult<Bound<'py, PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| Error::Argument(format!("observation arrays {shape:?}: {e}")))?;
    Ok(a.into_pyarray(py).into_any())
}

impl PyGraspEnvs {
    fn first(&self) -> &GraspEnv {
        &self.envs[0]
    }

    fn env(&self, index: usize) -> PyResult<&GraspEnv> {
        self.envs.get(index).ok_or_else(|| {
            Error::Argument(format!("index: value {index}: the batch has {} envs", self.envs.len())).into()
        })
    }

    /// Stacks observations into the arrays of the batched observation space.
    fn stack<'py>(&self, py: Python<'py>, obs: Vec<EnvObservation>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.first();
        let p = &e.params().obs;
        let (m, k) = (obs.len(), e.cameras().len());
        let (w, h) = (p.intrinsics.width, p.intrinsics.height);
        let d = PyDict::new(py);
        let target: Vec<i32> = obs.iter().map(|o| o.target as i32).collect();
        let take = |f: fn(&EnvObservation) -> &Vec<f32>| obs.iter().flat_map(|o| f(o).iter().copied()).collect();
        let seg: Vec<u16> = obs.iter().flat_map(|o| o.segmentation.iter().copied()).collect();
        match p.mode {
            ObsMode::Depth => {
                d.set_item("depth", array(py, &[m, k, h, w], take(|o| &o.depth))?)?;
                d.set_item("segmentation", array(py, &[m, k, h, w], seg)?)?;
                let (intr, extr) = e.camera_matrices();
                d.set_item("intrinsics", array(py, &[m, k, 3, 3], intr.repeat(m))?)?;
                d.set_item("extrinsics", array(py, &[m, k, 4, 4], extr.repeat(m))?)?;
            }
            ObsMode::Pointcloud => {
                d.set_item("points", array(py, &[m, p.points, 3], take(|o| &o.points))?)?;
                d.set_item("segmentation", array(py, &[m, p.points], seg)?)?;
            }
            ObsMode::Tsdf => {
                let r = p.tsdf_resolution;
                d.set_item("tsdf", array(py, &[m, r, r, r], take(|o| &o.tsdf))?)?;
                d.set_item("segmentation", array(py, &[m, r, r, r], seg)?)?;
            }
        }
        d.set_item("target", array(py, &[m, 1], target)?)?;
        Ok(d)
    }
}

fn info_dict<'py>(py: Python<'py>, info: &EnvInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("scene_id", &info.scene_id)?;
    d.set_item("scene_index", info.scene_index)?;
    d.set_item("split", &info.split)?;
    d.set_item("variant", info.variant.name())?;
    d.set_item("episode_seed", info.episode_seed)?;
    d.set_item("target_id", info.target)?;
    d.set_item("objects_left", info.objects_left)?;
    d.set_item("attempts", info.attempts)?;
    d.set_item("protocol_version", PROTOCOL_VERSION)?;
    Ok(d)
}

fn step_info<'py>(py: Python<'py>, r: &StepResult) -> PyResult<Bound<'py, PyDict>> {
    let d = info_dict(py, &r.info)?;
    let o = &r.outcome;
    d.set_item("is_success", o.is_success)?;
    d.set_item("failure_reason", o.failure_reason.map(|f| f.name()))?;
    d.set_item("grasped_object_id", r.grasped_object_id)?;
    d.set_item("judged_object_id", r.judged_object_id)?;
    d.set_item("neighbours_disturbed", r.neighbours_disturbed)?;
    d.set_item("grasp_width", o.width)?;
    d.set_item("target_height", o.target_height)?;
    d.set_item("max_neighbour_tilt", o.max_neighbour_tilt)?;
    d.set_item("max_neighbour_shift", o.max_neighbour_shift)?;
    d.set_item("path_length", o.path_length)?;
    Ok(d)
}

/// Reset options from their Python arguments (names parsed by the core).
fn reset_options(
    scene_index: Option<usize>,
    scene_id: Option<String>,
    variant: Option<&str>,
    target: Option<&str>,
) -> Result<ResetOptions, Error> {
    Ok(ResetOptions {
        scene_index,
        scene_id,
        variant: variant.map(str::parse).transpose()?,
        target: target.map(str::parse).transpose()?,
    })
}

/// An [`EpisodeLog`] as Python holds it (a flat dict, see [`PyGraspEnvs::episodes`]).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct PyEpisodeLog {
    seed: u64,
    scene_index: Option<usize>,
    scene_id: Option<String>,
    variant: Option<String>,
    target: Option<String>,
    actions: Vec<Vec<f64>>,
}

impl PyEpisodeLog {
    fn into_log(self) -> Result<EpisodeLog, Error> {
        let options = reset_options(self.scene_index, self.scene_id, self.variant.as_deref(), self.target.as_deref())?;
        Ok(EpisodeLog { seed: self.seed, options, actions: self.actions })
    }
}

fn log_dict<'py>(py: Python<'py>, log: &EpisodeLog) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let o = &log.options;
    d.set_item("seed", log.seed)?;
    d.set_item("scene_index", o.scene_index)?;
    d.set_item("scene_id", &o.scene_id)?;
    d.set_item("variant", o.variant.map(|v| v.name()))?;
    d.set_item("target", o.target.map(|t| t.name()))?;
    d.set_item("actions", &log.actions)?;
    Ok(d)
}

/// The core's defaults for every keyword argument of the Python envs that has one, under the
/// Python names: the envs' signatures take their defaults from here, so each is defined once.
///
/// Returns:
///     dict: scenes, split, gripper, variant, target, obs_mode, cameras, num_cameras,
///     camera_radius, camera_height, image_size, noise, noise_level, planner_noise, points,
///     tsdf_resolution, workspace, clutter, max_attempts, max_failures, render_size.
#[pyfunction]
pub fn env_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let s = EnvSettings::default();
    let d = PyDict::new(py);
    d.set_item("scenes", &s.scenes)?;
    d.set_item("split", &s.split)?;
    d.set_item("gripper", &s.gripper)?;
    d.set_item("variant", &s.variant)?;
    d.set_item("target", &s.target)?;
    d.set_item("obs_mode", &s.obs_mode)?;
    d.set_item("cameras", &s.cameras)?;
    d.set_item("num_cameras", s.num_cameras)?;
    d.set_item("camera_radius", s.camera_radius)?;
    d.set_item("camera_height", s.camera_height)?;
    d.set_item("image_size", (s.image_size[0], s.image_size[1]))?;
    d.set_item("noise", &s.noise)?;
    d.set_item("noise_level", s.noise_level)?;
    d.set_item("planner_noise", s.planner_noise)?;
    d.set_item("points", s.points)?;
    d.set_item("tsdf_resolution", s.tsdf_resolution)?;
    let w = s.workspace;
    d.set_item("workspace", (w[0], w[1], w[2], w[3], w[4], w[5]))?;
    d.set_item("clutter", s.clutter)?;
    d.set_item("max_attempts", s.max_attempts)?;
    d.set_item("max_failures", s.max_failures)?;
    d.set_item("render_size", (DEFAULT_RENDER_SIZE[0], DEFAULT_RENDER_SIZE[1]))?;
    Ok(d)
}

#[pymethods]
impl PyGraspEnvs {
    /// Loads the scene set and the gripper and builds `num_envs` envs over them.
    ///
    /// Args:
    ///     scenes: a scene directory; split: its split ("train", "test" or "all").
    ///     gripper: the gripper.
    ///     num_envs: batch size (1 for the single env).
    ///     replica: a directory of replicas of the scenes (grasps run in them), or None.
    ///     variant: "original" or "rearranged"; target: "any", "random" or "nearest_centre".
    ///     obs_mode: "depth", "pointcloud" or "tsdf".
    ///     rig, cameras, camera_radius, camera_height: the camera rig ("ring", "hemisphere"
    ///         or "side"), its camera count and placement, m.
    ///     image_width, image_height: pixels (57.8° horizontal field of view).
    ///     noise, noise_level: "none", "kinect" or "gamma", and its strength.
    ///     planner_noise: the planner's noise scale (0 = deterministic trials).
    ///     points, tsdf_resolution: point-cloud size and TSDF voxels per edge.
    ///     clutter: run the clutter-removal protocol; max_attempts (0 = twice the objects),
    ///         max_failures: its limits.
    ///     workspace: [xmin, ymin, zmin, xmax, ymax, zmax] m, or None for the default.
    ///     grasp_config: the grasp trial (its planner noise scale replaced by `planner_noise`).
    ///
    /// Every argument is required: the defaults are `env_defaults()`, applied by the caller.
    #[new]
    #[pyo3(signature = (scenes, split, gripper, *, num_envs, replica, variant, target,
        obs_mode, rig, cameras, camera_radius, camera_height, image_width, image_height, noise, noise_level,
        planner_noise, points, tsdf_resolution, clutter, max_attempts, max_failures, workspace, grasp_config))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenes: PathBuf,
        split: String,
        gripper: PyRef<'_, PyGripper>,
        num_envs: usize,
        replica: Option<PathBuf>,
        variant: &str,
        target: &str,
        obs_mode: &str,
        rig: &str,
        cameras: usize,
        camera_radius: f64,
        camera_height: f64,
        image_width: usize,
        image_height: usize,
        noise: &str,
        noise_level: f64,
        planner_noise: f64,
        points: usize,
        tsdf_resolution: usize,
        clutter: bool,
        max_attempts: usize,
        max_failures: u32,
        workspace: Option<Vec<f64>>,
        grasp_config: PyRef<'_, PyGraspConfig>,
    ) -> PyResult<Self> {
        let workspace = match workspace.as_deref() {
            None => EnvSettings::default().workspace,
            Some(&[a, b, c, d, e, f]) => [a, b, c, d, e, f],
            Some(v) => {
                return Err(Error::Argument(format!("workspace: {v:?}: expected 6 numbers (min xyz, max xyz)")).into());
            }
        };
        // Paths are resolved by the caller; the settings carry only the knobs here.
        let settings = EnvSettings {
            variant: variant.into(),
            target: target.into(),
            obs_mode: obs_mode.into(),
            cameras: rig.into(),
            num_cameras: cameras,
            camera_radius,
            camera_height,
            image_size: [image_width, image_height],
            noise: noise.into(),
            noise_level,
            planner_noise,
            points,
            tsdf_resolution,
            workspace,
            clutter,
            max_attempts,
            max_failures,
            ..EnvSettings::default()
        };
        let params = settings.params(grasp_config.0.clone()).map_err(Error::from)?;
        let model = (*gripper.model).clone();
        let envs = run(py, move || {
            let set = SceneSet::load(&scenes, &split, replica.as_deref())?;
            Ok(GraspEnv::batch(set, model, params, num_envs)?)
        })?;
        Ok(PyGraspEnvs { envs })
    }

    /// Everything the Python side needs to build its spaces.
    ///
    /// Returns:
    ///     dict: num_envs, obs_mode, views, width, height, points, tsdf_resolution,
    ///     max_objects, max_width (m), workspace_min/max (m), scene_ids, split, gripper,
    ///     clutter, protocol_version.
    fn spec(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let mut v = serde_json::to_value(self.first().spec()).map_err(|e| Error::Argument(format!("spec: {e}")))?;
        v["num_envs"] = self.envs.len().into();
        py_of(py, &v)
    }

    /// Resets the envs `indices` (each once, in increasing order) with `seeds` (one each);
    /// returns the stacked observations of those envs and their info dicts.
    #[pyo3(signature = (indices, seeds, *, scene_index=None, scene_id=None, variant=None, target=None))]
    #[allow(clippy::too_many_arguments)]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        indices: Vec<usize>,
        seeds: Vec<u64>,
        scene_index: Option<usize>,
        scene_id: Option<String>,
        variant: Option<&str>,
        target: Option<&str>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyList>)> {
        if indices.len() != seeds.len() {
            return Err(Error::Argument(format!(
                "seeds: {} seeds for {} indices {indices:?}: one seed per index",
                seeds.len(),
                indices.len()
            ))
            .into());
        }
        let options = reset_options(scene_index, scene_id, variant, target)?;
        let tasks: Vec<(usize, u64)> = indices.into_iter().zip(seeds).collect();
        let envs = &mut self.envs;
        let out = run(py, move || Ok(reset_many(envs, &tasks, &options)?))?;
        let infos = PyList::empty(py);
        let mut obs = Vec::with_capacity(out.len());
        for (o, i) in out {
            infos.append(info_dict(py, &i)?)?;
            obs.push(o);
        }
        Ok((self.stack(py, obs)?, infos))
    }

    /// Steps every env with its row of `actions` (num_envs × 8) in parallel; returns stacked
    /// observations, rewards, terminated, truncated and the info dicts.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyList>)>
    {
        // The core checks the number of rows and their length.
        let rows: Vec<Vec<f64>> = actions.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
        let envs = &mut self.envs;
        let out = run(py, move || Ok(step_many(envs, &rows)?))?;
        let m = out.len();
        let infos = PyList::empty(py);
        for r in &out {
            infos.append(step_info(py, r)?)?;
        }
        let reward: Vec<f64> = out.iter().map(|r| r.reward).collect();
        let terminated: Vec<bool> = out.iter().map(|r| r.terminated).collect();
        let truncated: Vec<bool> = out.iter().map(|r| r.truncated).collect();
        let obs = self.stack(py, out.into_iter().map(|r| r.observation).collect())?;
        Ok((obs, array(py, &[m], reward)?, array(py, &[m], terminated)?, array(py, &[m], truncated)?, infos))
    }

    /// Env `index`'s scene from an oblique camera and from above, side by side: uint8
    /// (height, 2·width, 3).
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        width: usize,
        height: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env(index)?;
        let img = run(py, || Ok(env.render_rgb(width, height)?))?;
        array(py, &[img.height, img.width, 3], img.data)
    }

    /// Env `index`'s first camera depth in its last observation: float32 (height, width), m.
    fn render_depth<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env(index)?;
        let k = env.params().obs.intrinsics;
        let depth = env.render_depth().map_err(Error::from)?;
        array(py, &[k.height, k.width], depth)
    }

    /// The normalized action of a grasp: `pose` a row-major 4x4 matrix (16 floats, m),
    /// `width` m. Components outside [-1, 1] mean the grasp lies outside the workspace.
    fn grasp_to_action(&self, pose: Vec<f64>, width: f64) -> PyResult<Vec<f64>> {
        let g = Grasp::from_row_major(&pose, width).map_err(Error::from)?;
        Ok(self.first().grasp_to_action(&g).to_vec())
    }

    /// Per env, the log of its current episode (None before its first reset): a dict of seed,
    /// scene_index, scene_id, variant, target (the reset options, None when unset) and
    /// actions (the steps so far, lists of 8 floats). `replay` rebuilds the episodes from it.
    fn episodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for env in &self.envs {
            match env.log() {
                Some(log) => out.append(log_dict(py, log)?)?,
                None => out.append(py.None())?,
            }
        }
        Ok(out)
    }

    /// Rebuilds every env's episode from `episodes` (one per env, as `episodes()` returns them,
    /// from a batch with the same arguments), in parallel and without returning observations.
    fn replay(&mut self, py: Python<'_>, episodes: Vec<Option<PyEpisodeLog>>) -> PyResult<()> {
        let logs =
            episodes.into_iter().map(|e| e.map(PyEpisodeLog::into_log).transpose()).collect::<Result<Vec<_>, _>>()?;
        let envs = &mut self.envs;
        run(py, move || Ok(replay_many(envs, &logs)?))
    }
}

/// The normalized action of a grasp in a workspace (min and max corners, m) with a gripper
/// opening of `max_width` m: `pose` a row-major 4x4 matrix (16 floats), `width` m. What a client
/// of a remote env computes locally from the env's spec.
#[pyfunction]
pub fn grasp_to_action(
    pose: Vec<f64>,
    width: f64,
    workspace_min: [f64; 3],
    workspace_max: [f64; 3],
    max_width: f64,
) -> PyResult<Vec<f64>> {
    let g = Grasp::from_row_major(&pose, width).map_err(Error::from)?;
    let ws = Workspace { min: workspace_min, max: workspace_max };
    Ok(encode_grasp(&g, &ws, max_width).to_vec())
}

/// Adds the class and `env_defaults` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGraspEnvs>()?;
    m.add_function(wrap_pyfunction!(grasp_to_action, m)?)?;
    m.add_function(wrap_pyfunction!(env_defaults, m)?)
}
