//! `r2s2r.scenes`: sampling, rearranging, loading and summarising scenes.

use std::path::PathBuf;

use pyo3::prelude::*;
use r2s2r_env::objects::{ObjectSet, ObjectSetParams, Split};
use r2s2r_env::scene::{self, Scene, SceneParams};

use crate::detach::{progress, run};
use crate::error::Error;

fn parse_split(split: &str) -> Result<Split, Error> {
    split.parse().map_err(Error::Argument)
}

fn scene_params(min_objects: usize, max_objects: usize) -> SceneParams {
    SceneParams { min_objects, max_objects, ..SceneParams::default() }
}

/// A JSON summary of a scene: id, source, and per object its id, category, mass and pose.
pub(crate) fn summary(s: &Scene) -> serde_json::Value {
    let objects: Vec<serde_json::Value> = s
        .objects
        .iter()
        .map(|o| {
            let t = o.pose.translation.vector;
            let q = o.pose.rotation.quaternion();
            serde_json::json!({
                "object": o.model.id,
                "category": o.category().name(),
                "mass": o.model.mass,
                "friction": o.model.friction,
                "position": [t.x, t.y, t.z],
                "quaternion": [q.i, q.j, q.k, q.w],
                "triangles": o.model.mesh.triangles.len(),
                "parts": o.model.parts.len(),
            })
        })
        .collect();
    serde_json::json!({
        "id": s.id,
        "source": serde_json::to_value(&s.source).expect("source serialises"),
        "seed": s.seed,
        "table": serde_json::to_value(&s.table).expect("table serialises"),
        "objects": objects,
    })
}

/// Samples `count` scenes from one split and writes them into `out` atomically.
///
/// Args:
///     split: "train" or "test".
///     count: number of scenes.
///     seed: scene seed; the same seed gives the same bytes.
///     out: output directory (replaced as a whole when the run succeeds).
///     object_seed: seed of the object set.
///     min_objects, max_objects: objects per scene.
///
/// Returns:
///     str: a JSON list of scene summaries.
#[pyfunction]
#[pyo3(signature = (split, count, seed, out, object_seed=0, min_objects=5, max_objects=10))]
#[allow(clippy::too_many_arguments)]
pub fn generate_scenes(
    py: Python<'_>,
    split: &str,
    count: usize,
    seed: u64,
    out: PathBuf,
    object_seed: u64,
    min_objects: usize,
    max_objects: usize,
) -> PyResult<String> {
    let split = parse_split(split)?;
    if count == 0 {
        return Err(Error::Argument("count: value 0 must be at least 1".into()).into());
    }
    run(py, move || {
        let set = ObjectSet::generate(&ObjectSetParams { seed: object_seed, ..Default::default() });
        let bar = progress(count, "scenes");
        let scenes =
            scene::generate_scenes(&set, split, count, seed, &scene_params(min_objects, max_objects), &|| bar.inc(1))?;
        bar.finish_and_clear();
        scene::save_scene_dir(&scenes, &out)?;
        Ok(serde_json::Value::Array(scenes.iter().map(summary).collect()).to_string())
    })
}

/// Rearranges every scene in `src`: same objects, new poses, settled again.
///
/// Args:
///     src: a directory of scene files.
///     seed: seed of the new poses.
///     out: output directory (written atomically).
///
/// Returns:
///     str: a JSON list of scene summaries.
#[pyfunction]
#[pyo3(signature = (src, seed, out))]
pub fn rearrange_scenes(py: Python<'_>, src: PathBuf, seed: u64, out: PathBuf) -> PyResult<String> {
    run(py, move || {
        let scenes = scene::load_scene_dir(&src)?;
        let bar = progress(scenes.len(), "rearrange");
        let params = SceneParams::default();
        let new: Vec<Scene> = scenes
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let r = scene::rearrange_scene(s, scene::scene_seed(seed, i as u64), &params);
                bar.inc(1);
                r
            })
            .collect::<Result<_, _>>()?;
        bar.finish_and_clear();
        scene::save_scene_dir(&new, &out)?;
        Ok(serde_json::Value::Array(new.iter().map(summary).collect()).to_string())
    })
}

/// Reads a scene file and returns its JSON summary (validating the file and its meshes).
///
/// Args:
///     path: a scene `.json` file.
///
/// Returns:
///     str: the scene summary as JSON.
#[pyfunction]
pub fn describe_scene(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    run(py, move || Ok(summary(&scene::load_scene(&path)?).to_string()))
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(generate_scenes, m)?)?;
    m.add_function(wrap_pyfunction!(rearrange_scenes, m)?)?;
    m.add_function(wrap_pyfunction!(describe_scene, m)?)?;
    Ok(())
}
