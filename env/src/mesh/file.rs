//! Choosing the mesh format from the file name.

use std::path::Path;

use super::{MeshError, TriMesh, read_obj, read_ply, read_stl, write_obj, write_ply, write_stl};

/// Largest mesh file read, bytes. A 4-million-triangle scan is about 100 MB as binary PLY and
/// 250 MB as OBJ; beyond that, repair and decomposition would take hours anyway. What a reader
/// builds from a file is a small multiple of its size, so this also bounds its memory.
pub const MAX_MESH_BYTES: u64 = 256 << 20;

/// Longest line of a text mesh (OBJ, ASCII STL), bytes. The longest records are polygon faces:
/// 1,000 corners written `v/vt/vn` with 7-digit indices are about 24 kB.
pub const MAX_MESH_LINE_BYTES: usize = 64 << 10;

/// The bytes of the mesh file at `path`: a regular file of at most [`MAX_MESH_BYTES`].
pub(crate) fn read_mesh_bytes(path: &Path) -> Result<Vec<u8>, MeshError> {
    crate::io::read_regular(path, MAX_MESH_BYTES).map_err(|e| MeshError::io(path, e))
}

/// Refuses text with a line longer than [`MAX_MESH_LINE_BYTES`], naming the line and its length.
pub(crate) fn check_line_lengths(path: &Path, bytes: &[u8]) -> Result<(), MeshError> {
    match crate::io::first_long_line(bytes, MAX_MESH_LINE_BYTES) {
        None => Ok(()),
        Some((line, len)) => Err(MeshError::format(
            path,
            format!("line {line}"),
            format!("is {len} bytes long, over the limit of {MAX_MESH_LINE_BYTES}"),
        )),
    }
}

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
