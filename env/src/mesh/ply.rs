//! PLY, the format of scene meshes: binary little-endian on write; ASCII and both binary
//! byte orders on read, with any numeric property types and polygon faces.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

use super::{MeshError, TriMesh};
use crate::math::Point3;

/// Writes `mesh` as binary little-endian PLY (float64 positions, so that a saved scene reloads
/// bit-exact; int32 indices), atomically.
pub fn write_ply(path: &Path, mesh: &TriMesh) -> Result<(), MeshError> {
    let mut buf = Vec::with_capacity(256 + mesh.vertices.len() * 24 + mesh.triangles.len() * 13);
    write!(
        buf,
        "ply\nformat binary_little_endian 1.0\ncomment r2s2r mesh, metres\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len()
    )
    .expect("writing to a Vec cannot fail");
    for p in &mesh.vertices {
        for c in p.iter() {
            buf.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        buf.push(3);
        for i in t {
            buf.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    crate::io::write_atomic(path, &buf).map_err(|e| MeshError::io(path, e))
}

/// Writes convex pieces as one PLY whose connected components are the pieces, each re-indexed
/// in order of first use: the order [`read_parts_ply`] gives back, so pieces read from a file
/// write out to the same bytes.
pub fn write_parts_ply(path: &Path, parts: &[TriMesh]) -> Result<(), MeshError> {
    let mut all = TriMesh::default();
    parts.iter().flat_map(|p| p.components()).for_each(|p| all.append(&p));
    write_ply(path, &all)
}

/// Reads pieces written by [`write_parts_ply`], one per connected component.
pub fn read_parts_ply(path: &Path) -> Result<Vec<TriMesh>, MeshError> {
    Ok(read_ply(path)?.components())
}

#[derive(Clone, Copy, Debug)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn decode(self, b: &[u8], little: bool) -> f64 {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().unwrap();
                (if little { <$t>::from_le_bytes(a) } else { <$t>::from_be_bytes(a) }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        }
    }
}

#[derive(Debug)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// Reads a PLY mesh (vertex `x y z` and face `vertex_indices`/`vertex_index` lists;
/// polygons are fan-triangulated, other elements and properties are skipped).
pub fn read_ply(path: &Path) -> Result<TriMesh, MeshError> {
    let file = std::fs::File::open(path).map_err(|e| MeshError::io(path, e))?;
    let mut r = BufReader::new(file);
    let fmt = |field: &str, reason: String| MeshError::format(path, field, reason);
    let mut line = String::new();
    let read_line = |r: &mut BufReader<std::fs::File>, line: &mut String| -> Result<(), MeshError> {
        line.clear();
        let n = r.read_line(line).map_err(|e| match e.kind() {
            std::io::ErrorKind::InvalidData => MeshError::format(path, "header", "is not text: not a PLY file"),
            _ => MeshError::io(path, e),
        })?;
        if n == 0 {
            return Err(MeshError::format(path, "header", "file ends before end_header"));
        }
        Ok(())
    };
    read_line(&mut r, &mut line)?;
    if line.trim() != "ply" {
        return Err(fmt("magic", format!("expected 'ply', found {:?}", line.trim())));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        read_line(&mut r, &mut line)?;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", f, _] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => return Err(fmt("format", format!("unknown encoding {other:?}"))),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count.parse().map_err(|_| fmt(&format!("element {name}"), format!("bad count {count:?}")))?,
                props: Vec::new(),
            }),
            ["property", "list", c, t, name] => {
                let (c2, t2) = (Scalar::parse(c), Scalar::parse(t));
                let el = elements.last_mut().ok_or_else(|| fmt("property", "property before any element".into()))?;
                match (c2, t2) {
                    (Some(c), Some(t)) => el.props.push(Property::List(name.to_string(), c, t)),
                    _ => return Err(fmt(&format!("property {name}"), format!("unknown list types {c:?} {t:?}"))),
                }
            }
            ["property", t, name] => {
                let el = elements.last_mut().ok_or_else(|| fmt("property", "property before any element".into()))?;
                let s =
                    Scalar::parse(t).ok_or_else(|| fmt(&format!("property {name}"), format!("unknown type {t:?}")))?;
                el.props.push(Property::Scalar(name.to_string(), s));
            }
            ["end_header"] => break,
            _ => {} // comment, obj_info, blank
        }
    }
    let encoding = encoding.ok_or_else(|| fmt("format", "missing format line".into()))?;
    let mut rest = Vec::new();
    r.read_to_end(&mut rest).map_err(|e| MeshError::io(path, e))?;
    let mut reader = ValueReader { data: &rest, pos: 0, encoding, path };

    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for el in &elements {
        let xyz: Vec<Option<usize>> = ["x", "y", "z"]
            .iter()
            .map(|n| el.props.iter().position(|p| matches!(p, Property::Scalar(s, _) if s == n)))
            .collect();
        for i in 0..el.count {
            let mut coords = [0.0; 3];
            let mut poly: Vec<i64> = Vec::new();
            for (pi, p) in el.props.iter().enumerate() {
                match p {
                    Property::Scalar(_, s) => {
                        let v = reader.scalar(*s, &el.name, i)?;
                        if let Some(k) = xyz.iter().position(|x| *x == Some(pi)) {
                            coords[k] = v;
                        }
                    }
                    Property::List(name, c, t) => {
                        let n = reader.scalar(*c, &el.name, i)? as usize;
                        let keep = el.name == "face" && (name == "vertex_indices" || name == "vertex_index");
                        for _ in 0..n {
                            let v = reader.scalar(*t, &el.name, i)?;
                            if keep {
                                poly.push(v as i64);
                            }
                        }
                    }
                }
            }
            if el.name == "vertex" {
                if xyz.iter().any(|x| x.is_none()) {
                    return Err(fmt("element vertex", "needs properties x, y and z".into()));
                }
                if coords.iter().any(|c| !c.is_finite()) {
                    return Err(fmt(&format!("vertex {i}"), format!("non-finite position {coords:?}")));
                }
                vertices.push(Point3::new(coords[0], coords[1], coords[2]));
            } else if el.name == "face" {
                if poly.len() < 3 {
                    return Err(fmt(&format!("face {i}"), format!("has {} vertices, needs at least 3", poly.len())));
                }
                for k in 1..poly.len() - 1 {
                    triangles.push([poly[0], poly[k], poly[k + 1]]);
                }
            }
        }
    }
    let n = vertices.len() as i64;
    let mut tris = Vec::with_capacity(triangles.len());
    for (i, t) in triangles.into_iter().enumerate() {
        if t.iter().any(|&v| v < 0 || v >= n) {
            return Err(fmt(&format!("face {i}"), format!("index {t:?} out of range for {n} vertices")));
        }
        tris.push([t[0] as u32, t[1] as u32, t[2] as u32]);
    }
    Ok(TriMesh { vertices, triangles: tris })
}

struct ValueReader<'a> {
    data: &'a [u8],
    pos: usize,
    encoding: Encoding,
    path: &'a Path,
}

impl ValueReader<'_> {
    fn scalar(&mut self, s: Scalar, element: &str, index: usize) -> Result<f64, MeshError> {
        let short = || MeshError::format(self.path, format!("{element} {index}"), "file ends early".to_string());
        if self.encoding == Encoding::Ascii {
            while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            let start = self.pos;
            while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if start == self.pos {
                return Err(short());
            }
            let word = std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("?");
            return word.parse::<f64>().map_err(|_| {
                MeshError::format(self.path, format!("{element} {index}"), format!("not a number: {word:?}"))
            });
        }
        let n = s.size();
        if self.pos + n > self.data.len() {
            return Err(short());
        }
        let v = s.decode(&self.data[self.pos..], self.encoding == Encoding::Little);
        self.pos += n;
        Ok(v)
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Vector3;

    #[test]
    fn binary_round_trip_keeps_topology() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("cube.ply");
        let cube = TriMesh::cuboid(Vector3::new(0.1, 0.2, 0.3));
        write_ply(&p, &cube).unwrap();
        let back = read_ply(&p).unwrap();
        assert_eq!(back.triangles, cube.triangles);
        assert_eq!(back, cube);
    }

    #[test]
    fn ascii_quads_are_triangulated() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("quad.ply");
        std::fs::write(
            &p,
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n\
             element face 1\nproperty list uchar uint vertex_index\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
        )
        .unwrap();
        let m = read_ply(&p).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn bad_index_names_the_face() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.ply");
        std::fs::write(
            &p,
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
             element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n3 0 1 7\n",
        )
        .unwrap();
        let e = read_ply(&p).unwrap_err().to_string();
        assert!(e.contains("face 0") && e.contains("bad.ply"), "{e}");
    }
}
