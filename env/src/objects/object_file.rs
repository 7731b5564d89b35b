//! The object file: one object outside any scene (an imported scan, say), as JSON beside its
//! surface and convex-piece PLY files.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Category, ObjectError, ObjectModel};
use crate::math::Real;
use crate::mesh::{MeshError, read_parts_ply, read_ply, write_parts_ply, write_ply};

/// The `format` field of every object file.
pub const OBJECT_FORMAT: &str = "r2s2r-object";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    format: String,
    version: u32,
    id: String,
    category: Category,
    mass: Real,
    friction: Real,
    mesh: String,
    parts: String,
    /// Free-form provenance (source file, scale, repair report).
    #[serde(default)]
    provenance: serde_json::Value,
}

/// Writes `dir/{id}.json`, `dir/{id}.ply` and `dir/{id}.parts.ply`, each atomically.
pub fn save_object(model: &ObjectModel, dir: &Path, provenance: serde_json::Value) -> Result<PathBuf, ObjectError> {
    crate::io::check_name(&model.id).map_err(|reason| ObjectError::BadId { reason })?;
    let mesh = format!("{}.ply", model.id);
    let parts = format!("{}.parts.ply", model.id);
    write_ply(&dir.join(&mesh), &model.mesh)?;
    write_parts_ply(&dir.join(&parts), &model.parts)?;
    let file = ObjectFile {
        format: OBJECT_FORMAT.into(),
        version: 1,
        id: model.id.clone(),
        category: model.category,
        mass: model.mass,
        friction: model.friction,
        mesh,
        parts,
        provenance,
    };
    let path = dir.join(format!("{}.json", model.id));
    let mut bytes = serde_json::to_vec_pretty(&file).expect("object file serialises");
    bytes.push(b'\n');
    crate::io::write_atomic(&path, &bytes)
        .map_err(|e| ObjectError::Mesh(MeshError::Io { path: path.clone(), source: e }))?;
    Ok(path)
}

/// Largest object file read, bytes: an object file is a dozen fields and a provenance note
/// (under 1 kB); its meshes are separate files.
pub const MAX_OBJECT_FILE_BYTES: u64 = 1 << 20;

/// Reads an object file (a regular file of at most [`MAX_OBJECT_FILE_BYTES`]) and its meshes.
pub fn load_object(path: &Path) -> Result<ObjectModel, ObjectError> {
    let fmt = |field: &str, reason: String| {
        ObjectError::Mesh(MeshError::Format { path: path.to_path_buf(), field: field.into(), reason })
    };
    let bytes = crate::io::read_regular(path, MAX_OBJECT_FILE_BYTES)
        .map_err(|e| ObjectError::Mesh(MeshError::Io { path: path.into(), source: e }))?;
    let file: ObjectFile = serde_json::from_slice(&bytes).map_err(|e| fmt("(json)", e.to_string()))?;
    if file.format != OBJECT_FORMAT || file.version != 1 {
        return Err(fmt(
            "format",
            format!("expected {OBJECT_FORMAT:?} version 1, found {:?} {}", file.format, file.version),
        ));
    }
    for (name, v) in [("mass", file.mass), ("friction", file.friction)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(fmt(name, format!("value {v} must be finite and positive")));
        }
    }
    crate::io::check_name(&file.id).map_err(|reason| fmt("id", reason))?;
    let mesh = crate::io::resolve_inside(path, &file.mesh).map_err(|reason| fmt("mesh", reason))?;
    let parts = crate::io::resolve_inside(path, &file.parts).map_err(|reason| fmt("parts", reason))?;
    Ok(ObjectModel {
        id: file.id,
        category: file.category,
        mesh: read_ply(&mesh)?,
        parts: read_parts_ply(&parts)?,
        mass: file.mass,
        friction: file.friction,
    })
}
