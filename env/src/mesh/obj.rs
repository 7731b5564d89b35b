//! Wavefront OBJ: positions and faces only; groups and objects are merged into one mesh.

use std::fmt::Write as _;
use std::path::Path;

use super::{MeshError, TriMesh};
use crate::io::quote_short;
use crate::math::Point3;

/// Reads the `v` and `f` records of an OBJ file into one mesh.
///
/// Face corners may be `v`, `v/vt`, `v//vn` or `v/vt/vn`, with 1-based or negative (relative)
/// indices; polygons are fan-triangulated. Texture coordinates, normals, materials, groups and
/// other records are ignored. Only a regular file of at most
/// [`MAX_MESH_BYTES`](super::MAX_MESH_BYTES) is read, with lines of at most
/// [`MAX_MESH_LINE_BYTES`](super::MAX_MESH_LINE_BYTES).
pub fn read_obj(path: &Path) -> Result<TriMesh, MeshError> {
    let bytes = super::read_mesh_bytes(path)?;
    parse_obj(path, &bytes)
}

/// Parses OBJ `bytes` (`path` names them in errors), as [`read_obj`]. A face corner must be an
/// integer index: `1.5` or `1e3` is refused, not truncated.
pub fn parse_obj(path: &Path, bytes: &[u8]) -> Result<TriMesh, MeshError> {
    super::check_line_lengths(path, bytes)?;
    let text = String::from_utf8_lossy(bytes);
    let mut vertices: Vec<Point3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        let field = |what: &str| format!("line {line_no} ({what})");
        match words.next() {
            Some("v") => {
                let mut c = [0.0; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let w = words
                        .next()
                        .ok_or_else(|| MeshError::format(path, field("v"), format!("has {k} coordinates, needs 3")))?;
                    *slot = w.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                        MeshError::format(path, field("v"), format!("bad coordinate {}", quote_short(w)))
                    })?;
                }
                vertices.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                poly.clear();
                for w in words {
                    let idx = w.split('/').next().unwrap_or("");
                    let n = vertices.len() as i64;
                    let v = idx
                        .parse::<i64>()
                        .ok()
                        .map(|k| if k < 0 { n + k } else { k - 1 })
                        .filter(|k| (0..n).contains(k))
                        .ok_or_else(|| {
                            MeshError::format(
                                path,
                                field("f"),
                                format!("corner {} is not a vertex index in 1..={n} or -{n}..=-1", quote_short(w)),
                            )
                        })?;
                    poly.push(v as u32);
                }
                if poly.len() < 3 {
                    let reason = format!("has {} corners, needs at least 3", poly.len());
                    return Err(MeshError::format(path, field("f"), reason));
                }
                triangles.extend((1..poly.len() - 1).map(|k| [poly[0], poly[k], poly[k + 1]]));
            }
            _ => {}
        }
    }
    if triangles.is_empty() {
        let reason = format!("no faces found ({} vertices); not an OBJ mesh?", vertices.len());
        return Err(MeshError::format(path, "f", reason));
    }
    Ok(TriMesh { vertices, triangles })
}

/// Writes `mesh` as ASCII OBJ (shortest round-trip decimal positions, triangles), atomically.
pub fn write_obj(path: &Path, mesh: &TriMesh) -> Result<(), MeshError> {
    let mut s = String::with_capacity(32 + mesh.vertices.len() * 40 + mesh.triangles.len() * 24);
    s.push_str("# r2s2r mesh, metres\n");
    for p in &mesh.vertices {
        writeln!(s, "v {} {} {}", p.x, p.y, p.z).expect("writing to a String cannot fail");
    }
    for t in &mesh.triangles {
        writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).expect("writing to a String cannot fail");
    }
    crate::io::write_atomic(path, s.as_bytes()).map_err(|e| MeshError::io(path, e))
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Vector3;

    fn read_str(text: &str) -> Result<TriMesh, MeshError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.obj");
        std::fs::write(&path, text).unwrap();
        read_obj(&path)
    }

    #[test]
    fn round_trip_is_exact() {
        let cube = TriMesh::cuboid(Vector3::new(0.1, 0.2, 0.3 + 1e-9));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cube.obj");
        write_obj(&path, &cube).unwrap();
        assert_eq!(read_obj(&path).unwrap(), cube);
    }

    #[test]
    fn corner_forms_negative_indices_and_polygons() {
        let m = read_str(
            "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvn 0 0 1\n\
             g quad\nf 1/1/1 2//1 3/1 4\no b\nv 0 0 1\nf -5 -4 -1 # comment\n",
        )
        .unwrap();
        assert_eq!(m.vertices.len(), 5);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 4]]);
    }

    #[test]
    fn errors_name_line_and_value() {
        let e = read_str("v 0 0 0\nv 1 0 0\nv 0 x 0\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("\"x\""), "{e}");
        let e = read_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("\"7\""), "{e}");
        let e = read_str("hello\n").unwrap_err().to_string();
        assert!(e.contains("m.obj") && e.contains("no faces"), "{e}");
    }

    #[test]
    fn regress_obj_face_indices_must_be_integers_in_range() {
        let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for (corner, why) in
            [("1.5", "1.5"), ("0", "\"0\""), ("-4", "-4"), ("99999999999999999999", "9999"), ("1e0", "1e0")]
        {
            let e = read_str(&format!("{v}f 1 2 {corner}\n")).unwrap_err().to_string();
            assert!(e.contains("m.obj") && e.contains("line 4 (f)") && e.contains(why), "{corner}: {e}");
        }
        let e = read_str(&format!("{v}f 1 2 {}\n", "3 ".repeat(40_000))).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("80006 bytes"), "{e}");
        let e = read_str("v 0 nan 0\n").unwrap_err().to_string();
        assert!(e.contains("line 1 (v)") && e.contains("nan"), "{e}");
    }
}
