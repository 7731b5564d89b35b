//! `r2s2r.label`: grasp candidates labelled by noisy trials in a scene or replica.

use std::path::PathBuf;
use std::time::Instant;

use pyo3::prelude::*;
use r2s2r_env::grasp::{LabelConfig, REASON_NAMES, RunControl, label_scene as run_labelling};
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::scene::load_scene;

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
    let config: LabelConfig =
        serde_json::from_str(config_json).map_err(|e| Error::Argument(format!("label config: {e}")))?;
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
        let seconds = start.elapsed().as_secs_f64();
        let n = data.candidates.len();
        let mut reasons = serde_json::Map::new();
        for (code, name) in REASON_NAMES.iter().enumerate() {
            let count = data.labels.reasons.iter().filter(|&&r| r as usize == code).count();
            reasons.insert(name.to_string(), count.into());
        }
        let summary = serde_json::json!({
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
        });
        Ok(summary.to_string())
    })
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(label_scene, m)?)?;
    Ok(())
}
