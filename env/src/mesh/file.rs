//! Choosing the mesh format from the file name.

use std::path::Path;

use super::{MeshError, TriMesh, read_obj, read_ply, read_stl, write_obj, write_ply, write_stl};

#[derive(Clone, Copy)]
enum Format {
    Obj,
    Ply,
    Stl,
}

fn format_of(path: &Path) -> Result<Format, MeshError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    match ext.as_str() {
        "obj" => Ok(Format::Obj),
        "ply" => Ok(Format::Ply),
        "stl" => Ok(Format::Stl),
        _ => Err(MeshError::UnknownFormat { path: path.into(), extension: ext }),
    }
}

/// Reads a mesh as OBJ, PLY or STL by the file's extension (case-insensitive).
///
/// The result is as stored: it may be open, unwelded or inconsistently wound; see
/// [`repair_mesh`](super::repair_mesh).
pub fn read_mesh(path: &Path) -> Result<TriMesh, MeshError> {
    match format_of(path)? {
        Format::Obj => read_obj(path),
        Format::Ply => read_ply(path),
        Format::Stl => read_stl(path),
    }
}

/// Writes a mesh as OBJ, PLY or STL by the file's extension (case-insensitive), atomically.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<(), MeshError> {
    match format_of(path)? {
        Format::Obj => write_obj(path, mesh),
        Format::Ply => write_ply(path, mesh),
        Format::Stl => write_stl(path, mesh),
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Vector3;

    #[test]
    fn extension_is_case_insensitive_and_unknown_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let cube = TriMesh::cuboid(Vector3::new(1.0, 1.0, 1.0));
        for name in ["a.OBJ", "b.Stl", "c.ply"] {
            let path = dir.path().join(name);
            write_mesh(&path, &cube).unwrap();
            assert_eq!(read_mesh(&path).unwrap().triangles.len(), 12, "{name}");
        }
        let e = read_mesh(&dir.path().join("scan.3ds")).unwrap_err().to_string();
        assert!(e.contains("scan.3ds") && e.contains("\"3ds\""), "{e}");
        let e = read_mesh(&dir.path().join("noext")).unwrap_err().to_string();
        assert!(e.contains("noext") && e.contains("unknown mesh file extension"), "{e}");
    }
}
