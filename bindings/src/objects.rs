//! `r2s2r.objects`: the procedural object set, and real meshes imported as objects.

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::prelude::*;
use r2s2r_env::stage::{CategoryCount, ImportSummary, import_object_file, import_params, write_object_set};

use crate::detach::run;
use crate::values::{py_of, value_class};

value_class!(
    /// What `import_object` wrote: the object file, its id and category, triangles before and
    /// after repair, extent, volume, mass, convex pieces and what repair changed.
    PyImportSummary(ImportSummary) as "ImportSummary", new: none
);

/// Builds the object set of `seed` and writes its recipes (not meshes) to `out` as JSON,
/// atomically; the same seed gives the same recipes on every machine. Returns per category the
/// train and test counts and the mean mass.
#[pyfunction]
pub fn generate_objects(py: Python<'_>, seed: u64, out: PathBuf) -> PyResult<Py<PyAny>> {
    let counts: BTreeMap<String, CategoryCount> = run(py, move || Ok(write_object_set(seed, &out)?))?;
    py_of(py, &serde_json::to_value(counts).map_err(|e| crate::error::Error::Argument(e.to_string()))?)
}

/// Times building the object set and sampling a 10-object scene (medians, seconds): a dict with
/// `build_all_s`, `scene_10_s`, `threads`, `repeats`.
#[pyfunction]
#[pyo3(signature = (repeats=5, seed=0))]
pub fn bench_objects(py: Python<'_>, repeats: usize, seed: u64) -> PyResult<Py<PyAny>> {
    let b = run(py, move || Ok(r2s2r_env::bench::bench_objects(repeats, seed)?))?;
    py_of(py, &serde_json::to_value(b).map_err(|e| crate::error::Error::Argument(e.to_string()))?)
}

/// Imports a real mesh (OBJ, STL or PLY): scales by `scale` to metres, turns a `up="y"` mesh
/// z-up, repairs, recentres into the canonical frame and decomposes it; writes `out/{id}.json`
/// and its PLY files. `id` defaults to the file name; `density` (kg/m³), `friction`, `scale`
/// and `up` default to the core's; `cache_dir` caches decompositions.
#[pyfunction]
#[pyo3(signature = (path, category, out, scale=None, up=None, id=None, density=None, friction=None, cache_dir=None))]
#[allow(clippy::too_many_arguments)]
pub fn import_object(
    py: Python<'_>,
    path: PathBuf,
    category: &str,
    out: PathBuf,
    scale: Option<f64>,
    up: Option<&str>,
    id: Option<String>,
    density: Option<f64>,
    friction: Option<f64>,
    cache_dir: Option<PathBuf>,
) -> PyResult<PyImportSummary> {
    let mut params = import_params(&path, category, id).map_err(crate::error::Error::from)?;
    params.scale = scale.unwrap_or(params.scale);
    params.density = density.unwrap_or(params.density);
    params.friction = friction.unwrap_or(params.friction);
    if let Some(u) = up {
        params.up = u.parse().map_err(crate::error::Error::from)?;
    }
    params.cache_dir = cache_dir;
    run(py, move || Ok(import_object_file(&path, &params, &out)?)).map(PyImportSummary)
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(generate_objects, m)?)?;
    m.add_function(wrap_pyfunction!(bench_objects, m)?)?;
    m.add_function(wrap_pyfunction!(import_object, m)?)?;
    m.add_class::<PyImportSummary>()?;
    Ok(())
}
