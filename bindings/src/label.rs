//! `r2s2r.label`: grasp candidates labelled by noisy trials in a scene or replica.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use r2s2r_env::grasp::{
    LabelConfig, LabelDataset, LabelRun, REASON_NAMES, RunControl, decode_candidates, encode_candidates,
    label_candidates, label_scene as run_labelling,
};
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::scene::load_scene;
use r2s2r_env::sim::GraspWorld;

use crate::detach::{progress, run};
use crate::error::Error;

/// Labels a saved scene or replica and writes its label dataset.
///
/// Args:
///     scene_path: a scene or replica JSON file.
///     urdf, manifest: the gripper's URDF and manifest.json.
///     package_root: folder that resolves package:// URIs (or None).
///     config_json: LabelConfig fields as a JSON object ("{}" for the defaults).
///     seed: the run's seed (candidates, trials, sensor noise).
///     out: the .npz to write; finished chunks are kept in OUT.partial/ so a rerun resumes.
///     show_progress: draw a progress bar on stderr.
///
/// Returns:
///     str: a JSON summary (candidates, positives, per-reason counts, seconds, cost per
///     labelled grasp).
///
/// Raises:
///     KeyboardInterrupt: on Ctrl-C, after saving the chunk in progress.
#[pyfunction]
#[pyo3(signature = (scene_path, urdf, manifest, package_root, config_json, seed, out, show_progress=true))]
#[allow(clippy::too_many_arguments)]
fn label_scene(
    py: Python<'_>,
    scene_path: PathBuf,
    urdf: PathBuf,
    manifest: PathBuf,
    package_root: Option<PathBuf>,
    config_json: &str,
    seed: u64,
    out: PathBuf,
    show_progress: bool,
) -> PyResult<String> {
    let config = parse_config(config_json)?;
    run(py, move || {
        let scene = load_scene(&scene_path)?;
        let gripper = GripperModel::load(&urdf, &manifest, package_root.as_deref())?;
        let start = Instant::now();
        let bar = progress(config.candidates, "labelling");
        if !show_progress {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        let mut control = |p: r2s2r_env::grasp::Progress| {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
            // Ctrl-C lands here between chunks: the chunk just finished is already saved.
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => RunControl::Continue,
                Err(_) => RunControl::Stop,
            }
        };
        let data = run_labelling(&scene, &gripper, &config, seed, Some(&out), &mut control)?;
        bar.finish_and_clear();
        Ok(summary(&data, &config, &out, start.elapsed().as_secs_f64()))
    })
}

/// The JSON summary of a finished run.
fn summary(data: &LabelDataset, config: &LabelConfig, out: &std::path::Path, seconds: f64) -> String {
    let n = data.candidates.len();
    let mut reasons = serde_json::Map::new();
    for (code, name) in REASON_NAMES.iter().enumerate() {
        let count = data.labels.reasons.iter().filter(|&&r| r as usize == code).count();
        reasons.insert(name.to_string(), count.into());
    }
    serde_json::json!({
        "out": out.display().to_string(),
        "scene": data.scene_id,
        "method": data.method(),
        "gripper": data.gripper,
        "candidates": n,
        "requested": config.candidates,
        "trials": config.labels.trials,
        "threshold": config.labels.threshold,
        "positives": data.labels.labels.iter().filter(|&&l| l == 1).count(),
        "reasons": reasons,
        "seconds": seconds,
        "ms_per_labelled_grasp": if n > 0 { 1e3 * seconds / n as f64 } else { 0.0 },
        "threads": rayon::current_num_threads(),
    })
    .to_string()
}

fn parse_config(config_json: &str) -> Result<LabelConfig, Error> {
    serde_json::from_str(config_json).map_err(|e| Error::Argument(format!("label config: {e}")))
}

/// A labelling run whose chunks are computed elsewhere (by Ray workers with
/// `label_trials`): sample once here, hand out chunks, take their codes back, finish. Chunks
/// accepted are saved in OUT.partial/, so an interrupted run resumes.
#[pyclass(module = "r2s2r._r2s2r")]
pub struct LabelPlan {
    run: Option<LabelRun>,
    config: LabelConfig,
    out: PathBuf,
    start: Instant,
}

#[pymethods]
impl LabelPlan {
    /// Plans the run: the same arguments as `label_scene` (no progress bar).
    #[new]
    #[pyo3(signature = (scene_path, urdf, manifest, package_root, config_json, seed, out))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene_path: PathBuf,
        urdf: PathBuf,
        manifest: PathBuf,
        package_root: Option<PathBuf>,
        config_json: &str,
        seed: u64,
        out: PathBuf,
    ) -> PyResult<Self> {
        let config = parse_config(config_json)?;
        let (c, o) = (config.clone(), out.clone());
        let job = run(py, move || {
            let scene = load_scene(&scene_path)?;
            let gripper = GripperModel::load(&urdf, &manifest, package_root.as_deref())?;
            Ok(LabelRun::plan(&scene, &gripper, &c, seed, Some(&o))?)
        })?;
        Ok(LabelPlan { run: Some(job), config, out, start: Instant::now() })
    }

    /// The chunks still to do, as (index, start, end) candidate ranges.
    fn missing(&self) -> PyResult<Vec<(usize, usize, usize)>> {
        Ok(self.live()?.missing().iter().map(|c| (c.index, c.start, c.end)).collect())
    }

    /// (candidates done, candidates in the run).
    fn progress(&self) -> PyResult<(usize, usize)> {
        let p = self.live()?.progress();
        Ok((p.done, p.total))
    }

    /// Candidates `start..end` as bytes for `label_trials`.
    fn candidates<'py>(&self, py: Python<'py>, start: usize, end: usize) -> PyResult<Bound<'py, PyBytes>> {
        let c = self.live()?.candidates();
        if start > end || end > c.len() {
            return Err(Error::Argument(format!("start, end: {start}..{end} outside 0..{}", c.len())).into());
        }
        Ok(PyBytes::new(py, &encode_candidates(&c[start..end])))
    }

    /// Takes chunk `index`'s reason codes (from `label_trials`) and saves them.
    fn accept(&mut self, index: usize, codes: Vec<u8>) -> PyResult<()> {
        self.run.as_mut().ok_or_else(finished)?.accept(index, codes).map_err(Error::from)?;
        Ok(())
    }

    /// Writes the label file once every chunk is in; returns the summary JSON.
    fn finish(&mut self, py: Python<'_>) -> PyResult<String> {
        let job = self.run.take().ok_or_else(finished)?;
        let (config, out, start) = (self.config.clone(), self.out.clone(), self.start);
        run(py, move || {
            let data = job.finish()?;
            Ok(summary(&data, &config, &out, start.elapsed().as_secs_f64()))
        })
    }
}

impl LabelPlan {
    fn live(&self) -> Result<&LabelRun, Error> {
        self.run.as_ref().ok_or_else(finished)
    }
}

fn finished() -> Error {
    Error::Argument("the run is already finished".into())
}

/// The world a worker process built last, reused while its tasks stay on one scene (building
/// one settles the scene, which costs as much as a few trials).
type WorldCache = Mutex<Option<(String, Arc<GraspWorld>)>>;
static WORLD: WorldCache = Mutex::new(None);

/// Runs the trials of encoded candidates (`LabelPlan.candidates`), the first of which is
/// candidate `first` of the run; returns their reason codes (N x K bytes). A Ray task.
#[pyfunction]
#[pyo3(signature = (scene_path, urdf, manifest, package_root, config_json, seed, candidates, first))]
#[allow(clippy::too_many_arguments)]
fn label_trials<'py>(
    py: Python<'py>,
    scene_path: PathBuf,
    urdf: PathBuf,
    manifest: PathBuf,
    package_root: Option<PathBuf>,
    config_json: &str,
    seed: u64,
    candidates: Vec<u8>,
    first: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    let config = parse_config(config_json)?;
    let key = format!("{}|{}|{}|{}", scene_path.display(), urdf.display(), manifest.display(), config_json);
    let codes = run(py, move || {
        let candidates = decode_candidates(&candidates)?;
        let cached = WORLD.lock().ok().and_then(|w| w.as_ref().filter(|(k, _)| *k == key).map(|(_, w)| w.clone()));
        let world = match cached {
            Some(w) => w,
            None => {
                let scene = load_scene(&scene_path)?;
                let gripper = GripperModel::load(&urdf, &manifest, package_root.as_deref())?;
                config.validate()?;
                let w = Arc::new(GraspWorld::new(&scene, &gripper, &config.trial)?);
                if let Ok(mut slot) = WORLD.lock() {
                    *slot = Some((key, w.clone()));
                }
                w
            }
        };
        Ok(label_candidates(&world, &candidates, first, &config.labels, seed)?)
    })?;
    Ok(PyBytes::new(py, &codes))
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(label_scene, m)?)?;
    m.add_function(wrap_pyfunction!(label_trials, m)?)?;
    m.add_class::<LabelPlan>()?;
    Ok(())
}
