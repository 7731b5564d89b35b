//! `r2s2r.objects`: the procedural object set.

use std::path::PathBuf;

use pyo3::prelude::*;
use r2s2r_env::objects::{Category, ObjectSet, ObjectSetParams, Split};

use crate::detach::run;
use crate::error::Error;

/// Builds the object set and writes its recipes (not meshes) as JSON, atomically.
///
/// Args:
///     seed: seed of the set; the same seed gives the same recipes on every machine.
///     out: the recipe file to write.
///
/// Returns:
///     str: JSON counts per category and split.
#[pyfunction]
#[pyo3(signature = (seed, out))]
pub fn generate_objects(py: Python<'_>, seed: u64, out: PathBuf) -> PyResult<String> {
    run(py, move || {
        let set = ObjectSet::generate(&ObjectSetParams { seed, ..Default::default() });
        // Building every object proves the recipes are sound before they are written.
        let models = set.build_all()?;
        let mut bytes = serde_json::to_vec_pretty(&serde_json::json!({
            "format": "r2s2r-object-set",
            "version": 1,
            "set": set,
        }))
        .expect("object set serialises");
        bytes.push(b'\n');
        r2s2r_env::io::write_atomic(&out, &bytes)
            .map_err(|e| Error::Argument(format!("{}: cannot write: {e}", out.display())))?;
        Ok(counts(&set, &models).to_string())
    })
}

fn counts(set: &ObjectSet, models: &[r2s2r_env::objects::ObjectModel]) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for c in Category::ALL {
        let mut entry = serde_json::Map::new();
        for (split, name) in [(Split::Train, "train"), (Split::Test, "test")] {
            let n = set.recipes.iter().zip(&set.splits).filter(|(r, s)| r.category() == c && **s == split).count();
            entry.insert(name.into(), n.into());
        }
        let masses: Vec<f64> = models.iter().filter(|m| m.category == c).map(|m| m.mass).collect();
        if !masses.is_empty() {
            entry.insert("mean_mass_kg".into(), (masses.iter().sum::<f64>() / masses.len() as f64).into());
        }
        out.insert(c.name().into(), entry.into());
    }
    out.into()
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(generate_objects, m)?)?;
    m.add_function(wrap_pyfunction!(bench_objects, m)?)?;
    m.add_function(wrap_pyfunction!(import_object, m)?)?;
    Ok(())
}

/// Times building the object set and sampling a 10-object scene (medians, seconds).
///
/// Args:
///     repeats: timed repetitions of each.
///     seed: seed of the object set and scenes.
///
/// Returns:
///     str: JSON with `build_all_s`, `scene_10_s`, `threads`, `repeats`.
#[pyfunction]
#[pyo3(signature = (repeats=5, seed=0))]
pub fn bench_objects(py: Python<'_>, repeats: usize, seed: u64) -> PyResult<String> {
    run(py, move || {
        let b = r2s2r_env::bench::bench_objects(repeats, seed)?;
        Ok(serde_json::to_string(&b).expect("bench serialises"))
    })
}

/// Imports a real mesh (OBJ, STL or PLY): scales, turns Y-up to Z-up, repairs, recentres
/// into the canonical frame and decomposes it; writes `out/{id}.json` and its PLY files.
///
/// Args:
///     path: the mesh file.
///     category: bottle, bowl, can or mug.
///     out: output directory.
///     scale: factor to metres (0.01 for centimetres, 0.001 for millimetres).
///     up: "z" or "y", the mesh's up axis.
///     id: object id (default: the file name without extension).
///     density: kg/m³; friction: Coulomb coefficient.
///     cache_dir: where convex decompositions are cached (None: no cache).
///
/// Returns:
///     str: JSON with the written file and the import report.
#[pyfunction]
#[pyo3(signature = (path, category, out, scale=1.0, up="z", id=None, density=500.0, friction=0.8, cache_dir=None))]
#[allow(clippy::too_many_arguments)]
pub fn import_object(
    py: Python<'_>,
    path: PathBuf,
    category: &str,
    out: PathBuf,
    scale: f64,
    up: &str,
    id: Option<String>,
    density: f64,
    friction: f64,
    cache_dir: Option<PathBuf>,
) -> PyResult<String> {
    let category: Category = category.parse().map_err(Error::from)?;
    let up = match up {
        "z" | "Z" => r2s2r_env::objects::UpAxis::Z,
        "y" | "Y" => r2s2r_env::objects::UpAxis::Y,
        other => return Err(Error::Argument(format!("up: unknown value {other:?} (expected y or z)")).into()),
    };
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::Argument(format!("scale: value {scale} must be positive")).into());
    }
    let id =
        id.unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or("object".into()));
    run(py, move || {
        let mut params = r2s2r_env::objects::ImportParams::new(id, category);
        params.scale = scale;
        params.up = up;
        params.density = density;
        params.friction = friction;
        params.cache_dir = cache_dir;
        let (model, report) = r2s2r_env::objects::import_object(&path, &params)?;
        let provenance = serde_json::json!({
            "source": path.display().to_string(),
            "scale": scale,
            "up": format!("{up:?}").to_lowercase(),
            "repair": report.repair.to_string(),
            "decomposition": params.decomposition.to_string(),
        });
        let file = r2s2r_env::objects::save_object(&model, &out, provenance)?;
        Ok(serde_json::json!({
            "file": file.display().to_string(),
            "id": model.id,
            "category": model.category.name(),
            "triangles_in": report.input_size.1,
            "triangles": model.mesh.triangles.len(),
            "extent_m": [report.extent.x, report.extent.y, report.extent.z],
            "volume_m3": report.volume,
            "mass_kg": model.mass,
            "hulls": report.hulls,
            "cached_decomposition": report.cached_decomposition,
            "repair": report.repair.to_string(),
        })
        .to_string())
    })
}
