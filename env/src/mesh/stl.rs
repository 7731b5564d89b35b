//! STL, binary and ASCII: a soup of triangles, welded into an indexed mesh on read.

use std::path::Path;

use super::{MeshError, TriMesh, weld_vertices};
use crate::io::quote_short;
use crate::math::{Point3, Real};

/// Reads a binary or ASCII STL file; corners at bit-identical positions become one vertex.
///
/// A file is binary when its size is exactly `84 + 50 × count` for the count at byte 80, even if
/// its header starts with `solid` (many exporters write that); otherwise a file starting with
/// `solid` is ASCII. Facet normals are ignored: the winding defines the orientation.
///
/// Only a regular file of at most [`MAX_MESH_BYTES`](super::MAX_MESH_BYTES) is read, and an ASCII
/// file's lines are at most [`MAX_MESH_LINE_BYTES`](super::MAX_MESH_LINE_BYTES) long.
pub fn read_stl(path: &Path) -> Result<TriMesh, MeshError> {
    let bytes = super::read_mesh_bytes(path)?;
    parse_stl(path, &bytes)
}

/// Parses STL `bytes` (`path` names them in errors), as [`read_stl`].
pub fn parse_stl(path: &Path, bytes: &[u8]) -> Result<TriMesh, MeshError> {
    let soup = if is_binary(bytes) {
        read_binary(path, bytes)?
    } else if bytes.trim_ascii_start().starts_with(b"solid") {
        super::check_line_lengths(path, bytes)?;
        read_ascii(path, &String::from_utf8_lossy(bytes))?
    } else if bytes.len() >= 84 {
        let n = u32::from_le_bytes(bytes[80..84].try_into().expect("4 bytes")) as u64;
        let reason =
            format!("header says {n} triangles ({} bytes) but the file has {} bytes", 84 + 50 * n, bytes.len());
        return Err(MeshError::format(path, "triangle count", reason));
    } else {
        let reason = format!("{} bytes is too short for binary STL and it does not start with 'solid'", bytes.len());
        return Err(MeshError::format(path, "header", reason));
    };
    if soup.is_empty() {
        return Err(MeshError::format(path, "facets", "the file has no triangles"));
    }
    let vertices = soup.iter().flatten().copied().collect();
    let triangles = (0..soup.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    Ok(weld_vertices(&TriMesh { vertices, triangles }, 0.0).0)
}

fn is_binary(bytes: &[u8]) -> bool {
    bytes.len() >= 84 && {
        let n = u32::from_le_bytes(bytes[80..84].try_into().expect("4 bytes")) as u64;
        84 + 50 * n == bytes.len() as u64
    }
}

fn read_binary(path: &Path, bytes: &[u8]) -> Result<Vec<[Point3; 3]>, MeshError> {
    let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes")) as Real;
    let n = (bytes.len() - 84) / 50;
    let mut soup = Vec::with_capacity(n);
    for i in 0..n {
        let base = 84 + 50 * i + 12;
        let corner =
            |k: usize| Point3::new(f32_at(base + 12 * k), f32_at(base + 12 * k + 4), f32_at(base + 12 * k + 8));
        let tri = [corner(0), corner(1), corner(2)];
        if let Some(p) = tri.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
            let reason = format!("non-finite corner {:?}", [p.x, p.y, p.z]);
            return Err(MeshError::format(path, format!("triangle {i}"), reason));
        }
        soup.push(tri);
    }
    Ok(soup)
}

fn read_ascii(path: &Path, text: &str) -> Result<Vec<[Point3; 3]>, MeshError> {
    let mut soup = Vec::new();
    let mut corners: Vec<Point3> = Vec::with_capacity(3);
    for (i, line) in text.lines().enumerate() {
        let field = || format!("line {}", i + 1);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => {
                let c: Vec<&str> = words.collect();
                let parsed: Option<Vec<Real>> =
                    c.iter().map(|w| w.parse::<Real>().ok().filter(|x| x.is_finite())).collect();
                match parsed {
                    Some(_) if corners.len() == 3 => {
                        return Err(MeshError::format(path, field(), "a fourth vertex in one facet".to_string()));
                    }
                    Some(p) if p.len() == 3 => corners.push(Point3::new(p[0], p[1], p[2])),
                    _ => {
                        return Err(MeshError::format(
                            path,
                            field(),
                            format!("bad vertex {}", quote_short(&c.join(" "))),
                        ));
                    }
                }
            }
            Some("endloop") => {
                if corners.len() != 3 {
                    let reason = format!("facet has {} vertices, needs 3", corners.len());
                    return Err(MeshError::format(path, field(), reason));
                }
                soup.push([corners[0], corners[1], corners[2]]);
                corners.clear();
            }
            Some("solid" | "facet" | "outer" | "endfacet" | "endsolid") | None => {}
            Some(other) => {
                return Err(MeshError::format(path, field(), format!("unexpected keyword {}", quote_short(other))));
            }
        }
    }
    Ok(soup)
}

/// Writes `mesh` as binary STL (float32 corners, facet normals from the winding), atomically.
pub fn write_stl(path: &Path, mesh: &TriMesh) -> Result<(), MeshError> {
    let mut buf = Vec::with_capacity(84 + 50 * mesh.triangles.len());
    let mut header = [0u8; 80];
    let title = b"r2s2r binary STL, metres";
    header[..title.len()].copy_from_slice(title);
    buf.extend_from_slice(&header);
    buf.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for i in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle(i);
        let normal = (b - a).cross(&(c - a)).try_normalize(0.0).unwrap_or_default();
        for v in [normal.x, normal.y, normal.z].into_iter().chain([a, b, c].iter().flat_map(|p| [p.x, p.y, p.z])) {
            buf.extend_from_slice(&(v as f32).to_le_bytes());
        }
        buf.extend_from_slice(&[0, 0]);
    }
    crate::io::write_atomic(path, &buf).map_err(|e| MeshError::io(path, e))
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Vector3;
    use crate::mesh::MAX_MESH_LINE_BYTES;

    #[test]
    fn binary_round_trip_welds_corners() {
        let cube = TriMesh::cuboid(Vector3::new(0.5, 0.25, 1.0));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cube.stl");
        write_stl(&path, &cube).unwrap();
        let m = read_stl(&path).unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        assert!(m.topology().is_watertight());
    }

    #[test]
    fn ascii_reads_and_bad_vertex_names_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.stl");
        let facet = |z: &str| {
            format!(
                "facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 {z}\n endloop\nendfacet\n"
            )
        };
        std::fs::write(&path, format!("solid t\n{}{}endsolid t\n", facet("0"), facet("1"))).unwrap();
        let m = read_stl(&path).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (4, 2));
        std::fs::write(&path, format!("solid t\n{}endsolid t\n", facet("1e"))).unwrap();
        let e = read_stl(&path).unwrap_err().to_string();
        assert!(e.contains("t.stl") && e.contains("line 6") && e.contains("1e"), "{e}");
    }

    #[test]
    fn truncated_binary_is_reported_with_sizes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cut.stl");
        write_stl(&path, &TriMesh::cuboid(Vector3::new(1.0, 1.0, 1.0))).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 7]).unwrap();
        let e = read_stl(&path).unwrap_err().to_string();
        assert!(e.contains("cut.stl") && e.contains("12 triangles") && e.contains("677 bytes"), "{e}");
    }

    #[test]
    fn regress_stl_counts_lines_and_values_are_bounded() {
        let p = Path::new("t.stl");
        let mut b = vec![0u8; 80];
        b.extend(u32::MAX.to_le_bytes());
        b.extend([0u8; 50]);
        let e = parse_stl(p, &b).unwrap_err().to_string();
        assert!(e.contains("t.stl") && e.contains("triangle count") && e.contains("4294967295"), "{e}");
        let long = format!("solid x\n{}\n", "a".repeat(MAX_MESH_LINE_BYTES + 1));
        let e = parse_stl(p, long.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("65537 bytes"), "{e}");
        let four = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n";
        let e = parse_stl(p, four.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("fourth vertex"), "{e}");
        let mut b = vec![0u8; 80];
        b.extend(1u32.to_le_bytes());
        b.extend([0u8; 12]);
        b.extend(f32::NAN.to_le_bytes());
        b.extend([0u8; 34]);
        let e = parse_stl(p, &b).unwrap_err().to_string();
        assert!(e.contains("triangle 0") && e.contains("non-finite"), "{e}");
    }
}
