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
