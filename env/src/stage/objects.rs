//! The object stages: write the procedural set's recipes, and import a real mesh as an object.

use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::StageError;
use crate::objects::{Category, ImportParams, ObjectSet, ObjectSetParams, Split, import_object, save_object};

/// Objects of one category in a written set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CategoryCount {
    /// Train-split recipes.
    pub train: usize,
    /// Test-split recipes.
    pub test: usize,
    /// Mean mass of the built objects, kg.
    pub mean_mass_kg: f64,
}

/// Builds the object set of `seed` (every object, which proves the recipes sound) and writes its
/// recipes, not meshes, to `out` as JSON, atomically. Returns the counts per category.
pub fn write_object_set(seed: u64, out: &Path) -> Result<BTreeMap<String, CategoryCount>, StageError> {
    let set = ObjectSet::generate(&ObjectSetParams { seed, ..Default::default() });
    let models = set.build_all()?;
    let file = serde_json::json!({ "format": "r2s2r-object-set", "version": 1, "set": set });
    let mut bytes = serde_json::to_vec_pretty(&file).map_err(|e| StageError::Argument {
        field: "set",
        value: String::new(),
        reason: e.to_string(),
    })?;
    bytes.push(b'\n');
    crate::io::write_atomic(out, &bytes).map_err(|e| StageError::Argument {
        field: "out",
        value: out.display().to_string(),
        reason: format!("cannot write: {e}"),
    })?;
    let count = |c: Category, split: Split| {
        set.recipes.iter().zip(&set.splits).filter(|(r, s)| r.category() == c && **s == split).count()
    };
    Ok(Category::ALL
        .iter()
        .map(|&c| {
            let masses: Vec<f64> = models.iter().filter(|m| m.category == c).map(|m| m.mass).collect();
            let mean = if masses.is_empty() { f64::NAN } else { masses.iter().sum::<f64>() / masses.len() as f64 };
            (
                c.name().to_string(),
                CategoryCount { train: count(c, Split::Train), test: count(c, Split::Test), mean_mass_kg: mean },
            )
        })
        .collect())
}

/// What `import` wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImportSummary {
    /// The object file written.
    pub file: String,
    /// The object's id.
    pub id: String,
    /// Its category.
    pub category: String,
    /// Triangles read.
    pub triangles_in: usize,
    /// Triangles after repair.
    pub triangles: usize,
    /// Bounding-box size, m.
    pub extent_m: [f64; 3],
    /// Enclosed volume, m³.
    pub volume_m3: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Convex pieces.
    pub hulls: usize,
    /// Whether the pieces came from the cache.
    pub cached_decomposition: bool,
    /// What repair changed.
    pub repair: String,
}

/// Imports the mesh file `path` (OBJ, STL or PLY) with `params` (scaled, turned z-up,
/// repaired, recentred, decomposed) and writes `out/{id}.json` with its PLY files.
pub fn import_object_file(path: &Path, params: &ImportParams, out: &Path) -> Result<ImportSummary, StageError> {
    if !(params.scale.is_finite() && params.scale > 0.0) {
        return Err(StageError::Argument {
            field: "scale",
            value: params.scale.to_string(),
            reason: "must be positive".into(),
        });
    }
    let (model, report) = import_object(path, params)?;
    let provenance = serde_json::json!({
        "source": path.display().to_string(),
        "scale": params.scale,
        "up": format!("{:?}", params.up).to_lowercase(),
        "repair": report.repair.to_string(),
        "decomposition": params.decomposition.to_string(),
    });
    let file = save_object(&model, out, provenance)?;
    Ok(ImportSummary {
        file: file.display().to_string(),
        id: model.id.clone(),
        category: model.category.name().to_string(),
        triangles_in: report.input_size.1,
        triangles: model.mesh.triangles.len(),
        extent_m: [report.extent.x, report.extent.y, report.extent.z],
        volume_m3: report.volume,
        mass_kg: model.mass,
        hulls: report.hulls,
        cached_decomposition: report.cached_decomposition,
        repair: report.repair.to_string(),
    })
}

/// Import parameters for the file `path` of `category` (by name) with the core's defaults; the
/// id defaults to the file name without its extension.
pub fn import_params(path: &Path, category: &str, id: Option<String>) -> Result<ImportParams, StageError> {
    let category = Category::from_str(category)?;
    // The id names the files written: one taken from the file's name keeps only the characters
    // a name may hold; one given is refused rather than changed.
    let id = id.unwrap_or_else(|| {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let safe: String = stem
            .chars()
            .map(|c| if crate::io::is_name_char(c) { c } else { '_' })
            .skip_while(|&c| c == '.')
            .take(crate::io::MAX_NAME_LEN)
            .collect();
        if safe.is_empty() { "object".into() } else { safe }
    });
    crate::io::check_name(&id).map_err(|reason| StageError::Argument { field: "id", value: id.clone(), reason })?;
    Ok(ImportParams::new(id, category))
}
