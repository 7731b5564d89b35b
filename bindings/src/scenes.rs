//! `r2s2r.scenes`: sampling, rearranging, loading and summarising scenes.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use r2s2r_env::objects::Split;
use r2s2r_env::scene::{self, SceneParams};
use r2s2r_env::stage::{SceneSummary, describe_scene_file, generate_scene_dir, rearrange_scene_dir};

use crate::detach::{progress, run};
use crate::error::Error;
use crate::values::value_class;

value_class!(
    /// What a scene holds: its id, source (ground truth, rearranged, or a replica and its
    /// method), seed, table, and per object its id, category, mass, friction, pose and mesh sizes.
    PySceneSummary(SceneSummary) as "SceneSummary", new: none
);

/// A scene loaded from its file (and its meshes), validated. Pickles as its path.
#[pyclass(module = "r2s2r._r2s2r", name = "Scene", frozen)]
pub struct PyScene {
    scene: Arc<scene::Scene>,
    path: PathBuf,
}

#[pymethods]
impl PyScene {
    /// Loads and validates the scene file `path`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let p = path.clone();
        let s = run(py, move || Ok(scene::load_scene(&p)?))?;
        Ok(PyScene { scene: Arc::new(s), path })
    }

    /// The scene's id.
    #[getter]
    fn id(&self) -> String {
        self.scene.id.clone()
    }

    /// The file it was loaded from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// Its summary: source, seed, table, objects.
    fn summary(&self) -> PySceneSummary {
        PySceneSummary(SceneSummary::of(&self.scene))
    }

    /// Writes the scene (JSON and meshes) into the folder `dir`; returns the scene file's path.
    fn save(&self, py: Python<'_>, dir: PathBuf) -> PyResult<PathBuf> {
        let s = self.scene.clone();
        run(py, move || Ok(scene::save_scene(&s, &dir)?))
    }

    fn __len__(&self) -> usize {
        self.scene.objects.len()
    }

    fn __repr__(&self) -> String {
        format!("Scene.load({:?})", self.path)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (PathBuf,))> {
        Ok((slf.get_type().getattr("load")?, (slf.get().path.clone(),)))
    }
}

/// Samples `count` scenes of `split` ("train" or "test") into the folder `out`, written whole
/// or not at all; the same seed gives the same bytes. `object_seed` is the object set's seed,
/// `min_objects` and `max_objects` bound the objects per scene (default: the core's). Returns
/// the scenes' summaries. An existing `out` is replaced only when it is empty or an earlier
/// output of `scenes generate`, unless `overwrite`.
#[pyfunction]
#[pyo3(signature = (split, count, seed, out, object_seed=0, min_objects=None, max_objects=None, overwrite=false))]
#[allow(clippy::too_many_arguments)]
pub fn generate_scenes(
    py: Python<'_>,
    split: &str,
    count: usize,
    seed: u64,
    out: PathBuf,
    object_seed: u64,
    min_objects: Option<usize>,
    max_objects: Option<usize>,
    overwrite: bool,
) -> PyResult<Vec<PySceneSummary>> {
    let split: Split = split.parse().map_err(Error::Argument)?;
    let mut params = SceneParams::default();
    params.min_objects = min_objects.unwrap_or(params.min_objects);
    params.max_objects = max_objects.unwrap_or(params.max_objects);
    let out = run(py, move || {
        let bar = progress(count, "scenes");
        let s = generate_scene_dir(split, count, seed, object_seed, &params, &out, overwrite, &|| bar.inc(1))?;
        bar.finish_and_clear();
        Ok(s)
    })?;
    Ok(out.into_iter().map(PySceneSummary).collect())
}

/// Rearranges every scene in the folder `src` (same objects, new poses, settled again) into
/// the folder `out`, written whole or not at all; `out` may not be or hold `src`, and replaces
/// only an earlier output of `scenes rearrange` unless `overwrite`. Returns the new scenes'
/// summaries.
#[pyfunction]
#[pyo3(signature = (src, seed, out, overwrite=false))]
pub fn rearrange_scenes(
    py: Python<'_>,
    src: PathBuf,
    seed: u64,
    out: PathBuf,
    overwrite: bool,
) -> PyResult<Vec<PySceneSummary>> {
    let out = run(py, move || {
        let bar = progress(0, "rearrange");
        let tick = |k: usize, n: usize| {
            bar.set_length(n as u64);
            bar.set_position(k as u64);
        };
        let s = rearrange_scene_dir(&src, seed, &out, overwrite, &tick)?;
        bar.finish_and_clear();
        Ok(s)
    })?;
    Ok(out.into_iter().map(PySceneSummary).collect())
}

/// Reads and validates the scene file `path` (and its meshes); returns its summary.
#[pyfunction]
pub fn describe_scene(py: Python<'_>, path: PathBuf) -> PyResult<PySceneSummary> {
    run(py, move || Ok(describe_scene_file(&path)?)).map(PySceneSummary)
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(generate_scenes, m)?)?;
    m.add_function(wrap_pyfunction!(rearrange_scenes, m)?)?;
    m.add_function(wrap_pyfunction!(describe_scene, m)?)?;
    m.add_class::<PySceneSummary>()?;
    m.add_class::<PyScene>()?;
    Ok(())
}
