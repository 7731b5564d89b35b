use crate::math::{Isometry3, Point3, Real, Vector3};

use super::MeshError;
use crate::union_find::find_root;

/// An indexed triangle mesh in metres, counter-clockwise (outward) winding.
///
/// It is the one mesh type of the core: procedural objects, imported scans, reconstructions
/// and convex hulls are all `TriMesh`es.
///
/// # Example
/// ```
/// # use r2s2r_env::prelude::*;
/// let cube = TriMesh::cuboid(Vector3::new(0.05, 0.05, 0.05));
/// assert!((cube.volume() - 0.001).abs() < 1e-12);
/// assert!(cube.topology().is_watertight());
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3>,
    /// Triangles as indices into `vertices`, wound counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh and checks that every index refers to a vertex.
    pub fn new(vertices: Vec<Point3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let n = vertices.len() as u32;
        if let Some((i, t)) = triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&v| v >= n)) {
            return Err(MeshError::Invalid {
                what: "mesh".into(),
                reason: format!("triangle {i} refers to vertex {t:?} but there are only {n} vertices"),
            });
        }
        Ok(TriMesh { vertices, triangles })
    }

    /// An axis-aligned box centred at the origin with the given half extents.
    pub fn cuboid(half: Vector3) -> Self {
        let mut vertices = Vec::with_capacity(8);
        for i in 0..8 {
            let s = |bit: i32| if i & bit != 0 { 1.0 } else { -1.0 };
            vertices.push(Point3::new(s(1) * half.x, s(2) * half.y, s(4) * half.z));
        }
        // Faces of the cube, each as two counter-clockwise triangles seen from outside.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        TriMesh { vertices, triangles }
    }

    /// The three corners of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Point3; 3] {
        let t = self.triangles[i];
        [self.vertices[t[0] as usize], self.vertices[t[1] as usize], self.vertices[t[2] as usize]]
    }

    /// Signed volume enclosed by the mesh, m³ (positive for outward winding).
    pub fn volume(&self) -> Real {
        (0..self.triangles.len())
            .map(|i| {
                let [a, b, c] = self.triangle(i);
                a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
            })
            .sum()
    }

    /// Total surface area, m².
    pub fn area(&self) -> Real {
        (0..self.triangles.len())
            .map(|i| {
                let [a, b, c] = self.triangle(i);
                (b - a).cross(&(c - a)).norm() / 2.0
            })
            .sum()
    }

    /// Centre of mass of the enclosed solid at uniform density.
    pub fn centroid(&self) -> Point3 {
        let mut acc = Vector3::zeros();
        let mut vol = 0.0;
        for i in 0..self.triangles.len() {
            let [a, b, c] = self.triangle(i);
            let v = a.coords.dot(&b.coords.cross(&c.coords)) / 6.0;
            acc += v * (a.coords + b.coords + c.coords) / 4.0;
            vol += v;
        }
        if vol.abs() < 1e-300 { Point3::origin() } else { Point3::from(acc / vol) }
    }

    /// Axis-aligned bounds `(min, max)`; both are the origin for an empty mesh.
    pub fn aabb(&self) -> (Point3, Point3) {
        let Some(first) = self.vertices.first() else {
            return (Point3::origin(), Point3::origin());
        };
        self.vertices.iter().fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
    }

    /// The mesh with every vertex moved by `iso`.
    pub fn transformed(&self, iso: &Isometry3) -> TriMesh {
        TriMesh { vertices: self.vertices.iter().map(|p| iso * p).collect(), triangles: self.triangles.clone() }
    }

    /// The mesh with every vertex scaled about the origin.
    pub fn scaled(&self, s: Real) -> TriMesh {
        TriMesh { vertices: self.vertices.iter().map(|p| p * s).collect(), triangles: self.triangles.clone() }
    }

    /// Appends another mesh as further components.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }

    /// The connected components (by shared vertices), each as its own mesh, in order of first triangle.
    pub fn components(&self) -> Vec<TriMesh> {
        let (labels, count) = self.component_labels();
        let mut out = vec![TriMesh::default(); count];
        let mut remap = vec![u32::MAX; self.vertices.len()];
        for (t, &label) in self.triangles.iter().zip(&labels) {
            let m = &mut out[label as usize];
            let mut tri = [0u32; 3];
            for (k, &v) in t.iter().enumerate() {
                if remap[v as usize] == u32::MAX {
                    remap[v as usize] = m.vertices.len() as u32;
                    m.vertices.push(self.vertices[v as usize]);
                }
                tri[k] = remap[v as usize];
            }
            m.triangles.push(tri);
        }
        out
    }

    /// Each triangle's connected component over shared vertices, numbered in order of first
    /// triangle, and the number of components.
    pub(crate) fn component_labels(&self) -> (Vec<u32>, usize) {
        let mut parent: Vec<u32> = (0..self.vertices.len() as u32).collect();
        for t in &self.triangles {
            let a = find_root(&mut parent, t[0]);
            for &v in &t[1..] {
                let b = find_root(&mut parent, v);
                if a != b {
                    parent[b as usize] = a;
                }
            }
        }
        let mut label_of_root = vec![u32::MAX; self.vertices.len()];
        let mut count = 0;
        let labels = self
            .triangles
            .iter()
            .map(|t| {
                let r = find_root(&mut parent, t[0]) as usize;
                if label_of_root[r] == u32::MAX {
                    label_of_root[r] = count;
                    count += 1;
                }
                label_of_root[r]
            })
            .collect();
        (labels, count as usize)
    }

    /// Topology report: boundary and non-manifold edges, orientation, Euler characteristic.
    pub fn topology(&self) -> super::MeshTopology {
        super::MeshTopology::of(self)
    }

    /// A stable content hash of the geometry (hex SHA-256 of the little-endian bytes).
    pub fn content_hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        for p in &self.vertices {
            for c in p.iter() {
                h.update(c.to_le_bytes());
            }
        }
        for t in &self.triangles {
            for i in t {
                h.update(i.to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn cube_is_closed_with_unit_properties() {
        let c = TriMesh::cuboid(Vector3::new(0.5, 1.0, 1.5));
        assert!((c.volume() - 6.0).abs() < 1e-12);
        assert!((c.area() - 2.0 * (2.0 + 3.0 + 6.0)).abs() < 1e-12);
        assert!(c.centroid().coords.norm() < 1e-12);
        let t = c.topology();
        assert!(t.is_watertight(), "{t:?}");
        assert_eq!(t.euler_characteristic, 2);
    }

    #[test]
    fn components_split_appended_meshes() {
        let mut m = TriMesh::cuboid(Vector3::new(1.0, 1.0, 1.0));
        m.append(&TriMesh::cuboid(Vector3::new(0.1, 0.1, 0.1)).transformed(&Isometry3::translation(5.0, 0.0, 0.0)));
        let parts = m.components();
        assert_eq!(parts.len(), 2);
        assert!((parts[1].volume() - 0.008).abs() < 1e-12);
    }
}
