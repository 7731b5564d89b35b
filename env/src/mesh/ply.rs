//! PLY, the format of scene meshes: binary little-endian on write; ASCII and both binary
//! byte orders on read, with any numeric property types and polygon faces.

use std::io::Write;
use std::path::Path;

use super::{MeshError, TriMesh};
use crate::io::quote_short;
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
    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
    /// The fewest bytes one value takes: its size in binary, one digit in ASCII.
    fn least_size(self, encoding: &Encoding) -> usize {
        if *encoding == Encoding::Ascii { 1 } else { self.size() }
    }
    /// The values of an integer type.
    fn range(self) -> (i64, i64) {
        match self {
            Scalar::I8 => (i8::MIN as i64, i8::MAX as i64),
            Scalar::U8 => (0, u8::MAX as i64),
            Scalar::I16 => (i16::MIN as i64, i16::MAX as i64),
            Scalar::U16 => (0, u16::MAX as i64),
            Scalar::I32 => (i32::MIN as i64, i32::MAX as i64),
            Scalar::U32 => (0, u32::MAX as i64),
            Scalar::F32 | Scalar::F64 => (i64::MIN, i64::MAX),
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

/// Largest PLY header, bytes. Real headers are well under 1 kB (a few elements, a dozen
/// properties, some comments); the bound keeps a file of one endless header line (`/dev/zero`
/// as a mesh was killed at 23.5 GB) from being read as a header.
pub const MAX_PLY_HEADER_BYTES: usize = 64 << 10;

/// Reads a PLY mesh (vertex `x y z` and face `vertex_indices`/`vertex_index` lists;
/// polygons are fan-triangulated, other elements and properties are skipped).
///
/// Only a regular file of at most [`MAX_MESH_BYTES`](super::MAX_MESH_BYTES) is read; see
/// [`parse_ply`] for what the contents must satisfy.
pub fn read_ply(path: &Path) -> Result<TriMesh, MeshError> {
    let bytes = super::read_mesh_bytes(path)?;
    parse_ply(path, &bytes)
}

/// Parses PLY `bytes` (`path` names them in errors), as [`read_ply`].
///
/// Every declared count is checked against the bytes left before it is used: an element's count
/// times the least size of one item (at least one byte, so that an element without properties
/// cannot declare 2^64 items), and each list's length likewise. Face indices and list lengths must
/// have integer types and integer values in their type's range.
pub fn parse_ply(path: &Path, bytes: &[u8]) -> Result<TriMesh, MeshError> {
    let fmt = |field: &str, reason: String| MeshError::format(path, field, reason);
    let (header, body) = split_header(path, bytes)?;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(fmt("magic", "the file does not start with the line 'ply': not a PLY file".into()));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = || format!("header line {}", n + 2);
        match words.as_slice() {
            ["format", f, _] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => return Err(fmt("format", format!("unknown encoding {}", quote_short(other)))),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count.parse().map_err(|_| {
                    fmt(&format!("element {}", short(name)), format!("count {} is not a count", quote_short(count)))
                })?,
                props: Vec::new(),
            }),
            ["property", "list", c, t, name] => {
                let el = elements.last_mut().ok_or_else(|| fmt(&at(), "property before any element".into()))?;
                let field = || format!("element {} property {}", short(&el.name), short(name));
                let (Some(cs), Some(ts)) = (Scalar::parse(c), Scalar::parse(t)) else {
                    let reason = format!("unknown list types {} {}", quote_short(c), quote_short(t));
                    return Err(fmt(&field(), reason));
                };
                if !cs.is_integer() {
                    return Err(fmt(&field(), format!("list length type {c} is not an integer type")));
                }
                if is_face_indices(&el.name, name) && !ts.is_integer() {
                    return Err(fmt(&field(), format!("face indices have type {t}, not an integer type")));
                }
                el.props.push(Property::List(name.to_string(), cs, ts));
            }
            ["property", t, name] => {
                let el = elements.last_mut().ok_or_else(|| fmt(&at(), "property before any element".into()))?;
                let s = Scalar::parse(t).ok_or_else(|| {
                    let field = format!("element {} property {}", short(&el.name), short(name));
                    fmt(&field, format!("unknown type {}", quote_short(t)))
                })?;
                el.props.push(Property::Scalar(name.to_string(), s));
            }
            _ => {} // comment, obj_info, blank
        }
    }
    let encoding = encoding.ok_or_else(|| fmt("format", "missing format line".into()))?;
    check_counts(path, &elements, &encoding, body.len())?;
    let mut reader = ValueReader { data: body, pos: 0, encoding, path };

    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for el in &elements {
        let xyz: Vec<Option<usize>> = ["x", "y", "z"]
            .iter()
            .map(|n| el.props.iter().position(|p| matches!(p, Property::Scalar(s, _) if s == n)))
            .collect();
        if el.name == "vertex" && xyz.iter().any(|x| x.is_none()) {
            return Err(fmt("element vertex", "needs properties x, y and z".into()));
        }
        let mut poly: Vec<i64> = Vec::new();
        for i in 0..el.count {
            let mut coords = [0.0; 3];
            poly.clear();
            for (pi, p) in el.props.iter().enumerate() {
                match p {
                    Property::Scalar(_, s) => {
                        let v = reader.scalar(*s, &el.name, i)?;
                        if let Some(k) = xyz.iter().position(|x| *x == Some(pi)) {
                            coords[k] = v;
                        }
                    }
                    Property::List(name, c, t) => {
                        let n = reader.scalar(*c, &el.name, i)?;
                        let left = reader.data.len() - reader.pos;
                        if n < 0.0 || n * t.least_size(&reader.encoding) as f64 > left as f64 {
                            let field = format!("{} {i} {}", short(&el.name), short(name));
                            return Err(fmt(&field, format!("list length {n} does not fit the {left} bytes left")));
                        }
                        let keep = is_face_indices(&el.name, name);
                        for _ in 0..n as usize {
                            let v = reader.scalar(*t, &el.name, i)?;
                            if keep {
                                poly.push(v as i64);
                            }
                        }
                    }
                }
            }
            if el.name == "vertex" {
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

fn is_face_indices(element: &str, property: &str) -> bool {
    element == "face" && (property == "vertex_indices" || property == "vertex_index")
}

/// A header word for a field name, cut short (the quotes of [`quote_short`] would double them).
fn short(word: &str) -> &str {
    word.char_indices().nth(32).map_or(word, |(cut, _)| &word[..cut])
}

/// The header's text (through `end_header`) and the bytes after it.
fn split_header<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a str, &'a [u8]), MeshError> {
    let window = &bytes[..bytes.len().min(MAX_PLY_HEADER_BYTES)];
    let mut at = 0;
    for line in window.split_inclusive(|&b| b == b'\n') {
        at += line.len();
        if line.ends_with(b"\n") && line.trim_ascii() == b"end_header" {
            let text = std::str::from_utf8(&bytes[..at]).map_err(|e| {
                let reason = format!("byte {} is not text: not a PLY file", e.valid_up_to());
                MeshError::format(path, "header", reason)
            })?;
            return Ok((text, &bytes[at..]));
        }
    }
    let reason = if bytes.len() > MAX_PLY_HEADER_BYTES {
        format!("no end_header line in the first {MAX_PLY_HEADER_BYTES} bytes")
    } else {
        format!("the file ({} bytes) ends before an end_header line", bytes.len())
    };
    Err(MeshError::format(path, "header", reason))
}

/// Refuses declared counts whose items could not fit in the `body_len` bytes after the header.
fn check_counts(path: &Path, elements: &[Element], encoding: &Encoding, body_len: usize) -> Result<(), MeshError> {
    let mut need: u128 = 0;
    for el in elements {
        let each: usize = el
            .props
            .iter()
            .map(|p| match p {
                Property::Scalar(_, s) | Property::List(_, s, _) => s.least_size(encoding),
            })
            .sum();
        need += el.count as u128 * each.max(1) as u128;
        if need > body_len as u128 {
            let reason = format!(
                "count {} needs at least {need} bytes of data with the elements before it; the file has {body_len}",
                el.count
            );
            return Err(MeshError::format(path, format!("element {}", short(&el.name)), reason));
        }
    }
    Ok(())
}

struct ValueReader<'a> {
    data: &'a [u8],
    pos: usize,
    encoding: Encoding,
    path: &'a Path,
}

impl ValueReader<'_> {
    fn scalar(&mut self, s: Scalar, element: &str, index: usize) -> Result<f64, MeshError> {
        let ends =
            || MeshError::format(self.path, format!("{} {index}", short(element)), "file ends early".to_string());
        if self.encoding == Encoding::Ascii {
            while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            let start = self.pos;
            while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if start == self.pos {
                return Err(ends());
            }
            let word = std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("?");
            let bad = |what: &str| {
                let field = format!("{} {index}", short(element));
                MeshError::format(self.path, field, format!("{} is not {what}", quote_short(word)))
            };
            if !s.is_integer() {
                return word.parse::<f64>().map_err(|_| bad("a number"));
            }
            let (lo, hi) = s.range();
            return match word.parse::<i64>() {
                Ok(v) if (lo..=hi).contains(&v) => Ok(v as f64),
                _ => Err(bad(&format!("an integer in {lo}..={hi}"))),
            };
        }
        let n = s.size();
        if self.pos + n > self.data.len() {
            return Err(ends());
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

    fn parse(text: &[u8]) -> Result<TriMesh, String> {
        parse_ply(Path::new("t.ply"), text).map_err(|e| e.to_string())
    }

    const HEAD: &str =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";

    #[test]
    fn regress_ply_element_without_properties_cannot_declare_2_pow_64_items() {
        // Looped forever: 18446744073709551615 items of nothing.
        let e = parse(b"ply\nformat ascii 1.0\nelement junk 18446744073709551615\nend_header\n0 0 0\n").unwrap_err();
        assert!(e.contains("t.ply") && e.contains("element junk") && e.contains("18446744073709551615"), "{e}");
        let e = parse(
            format!(
                "{HEAD}element face 1000000\nproperty list uchar int vertex_indices\nend_header\n{}",
                "0 ".repeat(9)
            )
            .as_bytes(),
        )
        .unwrap_err();
        assert!(e.contains("element face") && e.contains("count 1000000"), "{e}");
    }

    #[test]
    fn regress_ply_header_is_bounded() {
        let mut endless = b"ply\ncomment ".to_vec();
        endless.resize(MAX_PLY_HEADER_BYTES + 10, b'a');
        let e = parse(&endless).unwrap_err();
        assert!(e.contains("header") && e.contains("no end_header") && e.contains("65536"), "{e}");
        let e = parse(b"ply\nformat ascii 1.0\nelement vertex 0\n").unwrap_err();
        assert!(e.contains("ends before an end_header"), "{e}");
        let e = parse(b"root:x:0:0:root:/root:/bin/bash\nend_header\n").unwrap_err();
        assert!(e.contains("magic") && !e.contains("root:x"), "must not echo the file: {e}");
    }

    #[test]
    fn regress_ply_list_lengths_are_bounded() {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
                      property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
            .to_vec();
        b.extend(u32::MAX.to_le_bytes());
        let e = parse(&b).unwrap_err();
        assert!(e.contains("face 0 vertex_indices") && e.contains("list length 4294967295"), "{e}");
        let neg = format!(
            "{HEAD}element face 1\nproperty list char int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n"
        );
        let e = parse(neg.as_bytes()).unwrap_err();
        assert!(e.contains("list length -3"), "{e}");
    }

    #[test]
    fn regress_ply_float_face_indices_are_refused() {
        let body = "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1.7 2\n";
        let e = parse(format!("{HEAD}element face 1\nproperty list uchar float vertex_indices\n{body}").as_bytes())
            .unwrap_err();
        assert!(e.contains("property vertex_indices") && e.contains("type float"), "{e}");
        let e = parse(format!("{HEAD}element face 1\nproperty list uchar int vertex_indices\n{body}").as_bytes())
            .unwrap_err();
        assert!(e.contains("face 0") && e.contains("\"1.7\" is not an integer"), "{e}");
        let e = parse(format!("{HEAD}element face 1\nproperty list float int vertex_indices\n{body}").as_bytes())
            .unwrap_err();
        assert!(e.contains("list length type float"), "{e}");
        let e = parse(
            format!("{HEAD}element face 1\nproperty list uchar uchar vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 256\n")
                .as_bytes(),
        )
        .unwrap_err();
        assert!(e.contains("\"256\" is not an integer in 0..=255"), "{e}");
    }

    #[test]
    fn regress_ply_non_finite_and_truncated_vertices() {
        let e = parse(format!("{HEAD}end_header\n0 0 0\n1 nan 0\n0 1 0\n").as_bytes()).unwrap_err();
        assert!(e.contains("vertex 1") && e.contains("NaN"), "{e}");
        let e = parse(format!("{HEAD}end_header\n0 0 0\n1 0 0\n0 1\n").as_bytes()).unwrap_err();
        assert!(e.contains("vertex 2") && e.contains("ends early"), "{e}");
        let e = parse(format!("{HEAD}end_header\n0 0 0\n1 0 0\n0 1 0.{}\n", "9".repeat(5000)).as_bytes());
        assert!(e.is_ok(), "a long number is a (large) number: {e:?}");
        let e = parse(format!("{HEAD}end_header\n0 0 0\n1 0 0\n0 1 {}\n", "x".repeat(5000)).as_bytes()).unwrap_err();
        assert!(e.contains("vertex 2") && e.len() < 200, "the value is quoted short: {e}");
    }
}
