//! `r2s2r.label`: grasp candidates labelled by noisy trials in a scene or replica.

use std::path::PathBuf;
use std::time::Instant;

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use r2s2r_env::grasp::{LabelConfig, LabelRun, RunControl, decode_candidates, encode_candidates};
use r2s2r_env::scene::load_scene;
use r2s2r_env::stage::{LabelReport, WorkerWorlds, label_file};

use crate::detach::{progress, run};
use crate::error::Error;
use crate::sim::PyGripper;
use crate::values::{json_text, value_class};

value_class!(
    /// One labelling run: candidates, their sampling, trials and threshold (`labels`), the
    /// grasp trial (`trial`), the rig and noise of the training inputs (`observe`), the TSDFs,
    /// the cloud size and the chunk size of a resumable run.
    PyLabelConfig(LabelConfig) as "LabelConfig", new: default
);

value_class!(
    /// What a labelling run wrote: the file, the scene and its method, the gripper, candidates,
    /// positives, trials per outcome, seconds and milliseconds per labelled grasp.
    PyLabelReport(LabelReport) as "LabelReport", new: none
);

/// Labels the scene or replica file `scene_path` with `gripper` under `config` and writes the
/// label dataset `out` (.npz); finished chunks are kept in OUT.partial/ so a rerun resumes.
/// Draws a progress bar on stderr with `show_progress`. Raises KeyboardInterrupt on Ctrl-C,
/// after saving the chunk in progress.
#[pyfunction]
#[pyo3(signature = (scene_path, gripper, config, seed, out, show_progress=true))]
fn label_scene(
    py: Python<'_>,
    scene_path: PathBuf,
    gripper: PyRef<'_, PyGripper>,
    config: PyRef<'_, PyLabelConfig>,
    seed: u64,
    out: PathBuf,
    show_progress: bool,
) -> PyResult<PyLabelReport> {
    let (config, model) = (config.0.clone(), gripper.model.clone());
    run(py, move || {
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
        let report = label_file(&scene_path, &model, &config, seed, &out, &mut control)?;
        bar.finish_and_clear();
        Ok(report)
    })
    .map(PyLabelReport)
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
    fn new(
        py: Python<'_>,
        scene_path: PathBuf,
        gripper: PyRef<'_, PyGripper>,
        config: PyRef<'_, PyLabelConfig>,
        seed: u64,
        out: PathBuf,
    ) -> PyResult<Self> {
        let (c, o, model) = (config.0.clone(), out.clone(), gripper.model.clone());
        let job = run(py, move || {
            let scene = load_scene(&scene_path)?;
            Ok(LabelRun::plan(&scene, &model, &c, seed, Some(&o))?)
        })?;
        Ok(LabelPlan { run: Some(job), config: config.0.clone(), out, start: Instant::now() })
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

    /// Writes the label file once every chunk is in; returns its report.
    fn finish(&mut self, py: Python<'_>) -> PyResult<PyLabelReport> {
        let job = self.run.take().ok_or_else(finished)?;
        let (config, out, start) = (self.config.clone(), self.out.clone(), self.start);
        run(py, move || {
            let data = job.finish()?;
            Ok(LabelReport::new(&data, &config, &out, start.elapsed().as_secs_f64()))
        })
        .map(PyLabelReport)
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

/// The world this worker process built last (see `WorkerWorlds`).
static WORLDS: WorkerWorlds = WorkerWorlds::new();

/// Runs the trials of encoded candidates (`LabelPlan.candidates`), the first of which is
/// candidate `first` of the run; returns their reason codes (N x K bytes). A Ray task.
#[pyfunction]
fn label_trials<'py>(
    py: Python<'py>,
    scene_path: PathBuf,
    gripper: PyRef<'py, PyGripper>,
    config: PyRef<'py, PyLabelConfig>,
    seed: u64,
    candidates: Vec<u8>,
    first: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    let key = format!(
        "{}|{}|{}|{}",
        scene_path.display(),
        gripper.urdf.display(),
        gripper.manifest.display(),
        json_text(&config.0)
    );
    let (config, model) = (config.0.clone(), gripper.model.clone());
    let codes = run(py, move || {
        let candidates = decode_candidates(&candidates)?;
        Ok(WORLDS.trials(&key, &scene_path, &model, &config, seed, &candidates, first)?)
    })?;
    Ok(PyBytes::new(py, &codes))
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(label_scene, m)?)?;
    m.add_function(wrap_pyfunction!(label_trials, m)?)?;
    m.add_class::<LabelPlan>()?;
    m.add_class::<PyLabelConfig>()?;
    m.add_class::<PyLabelReport>()?;
    Ok(())
}
