//! Inside-or-outside queries against a closed mesh, for occupancy labels and volumetric IoU.

use rayon::prelude::*;

use super::TriMesh;
use crate::math::{Point3, Real};

/// A closed, outward mesh indexed for point-containment queries.
///
/// A query casts a ray up the z axis and sums the crossings above the point, +1 where the ray
/// leaves the solid (face normal up) and −1 where it enters; the point is inside when the sum
/// is positive. Triangles are bucketed on an xy grid, so a query tests only the triangles
/// above it. Rays are nudged by a fixed sub-nanometre offset so that they do not run exactly
/// through the shared edges and vertices of regular meshes, which would count one crossing twice.
pub struct InsideTest {
    tris: Vec<[Point3; 3]>,
    lo: [Real; 2],
    cell: Real,
    dims: [usize; 2],
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl InsideTest {
    /// Indexes `mesh`, which should be watertight and outward for the answers to mean anything.
    pub fn new(mesh: &TriMesh) -> Self {
        let tris: Vec<[Point3; 3]> = (0..mesh.triangles.len()).map(|i| mesh.triangle(i)).collect();
        let (lo, hi) = mesh.aabb();
        let ext = [(hi.x - lo.x).max(1e-12), (hi.y - lo.y).max(1e-12)];
        let side = ((tris.len() as Real).sqrt().ceil() as usize).clamp(1, 512);
        let cell = ext[0].max(ext[1]) / side as Real;
        let dims = [((ext[0] / cell) as usize + 1).min(side + 1), ((ext[1] / cell) as usize + 1).min(side + 1)];
        let lo = [lo.x, lo.y];
        let range = |t: &[Point3; 3], a: usize, d: usize| {
            let (mn, mx) = t.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(mn, mx), p| {
                let c = if a == 0 { p.x } else { p.y };
                (mn.min(c), mx.max(c))
            });
            let f = |c: Real| (((c - lo[a]) / cell).floor().max(0.0) as usize).min(d - 1);
            f(mn)..=f(mx)
        };
        let mut counts = vec![0u32; dims[0] * dims[1] + 1];
        for t in &tris {
            for i in range(t, 0, dims[0]) {
                for j in range(t, 1, dims[1]) {
                    counts[i * dims[1] + j + 1] += 1;
                }
            }
        }
        for c in 1..counts.len() {
            counts[c] += counts[c - 1];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; *counts.last().unwrap() as usize];
        for (ti, t) in tris.iter().enumerate() {
            for i in range(t, 0, dims[0]) {
                for j in range(t, 1, dims[1]) {
                    let c = i * dims[1] + j;
                    items[fill[c] as usize] = ti as u32;
                    fill[c] += 1;
                }
            }
        }
        InsideTest { tris, lo, cell, dims, starts: counts, items }
    }

    /// Whether `p` lies inside the solid.
    pub fn contains(&self, p: &Point3) -> bool {
        let x = p.x + 1.234_567e-10;
        let y = p.y + 2.345_678_9e-10;
        let ci = ((x - self.lo[0]) / self.cell).floor();
        let cj = ((y - self.lo[1]) / self.cell).floor();
        if ci < 0.0 || cj < 0.0 || ci as usize >= self.dims[0] || cj as usize >= self.dims[1] {
            return false;
        }
        let c = ci as usize * self.dims[1] + cj as usize;
        let mut winding = 0i32;
        for &ti in &self.items[self.starts[c] as usize..self.starts[c + 1] as usize] {
            let [a, b, t] = &self.tris[ti as usize];
            // Signed areas of the xy projection; the point is inside when all share a sign.
            let e = |u: &Point3, v: &Point3| (v.x - u.x) * (y - u.y) - (v.y - u.y) * (x - u.x);
            let (w0, w1, w2) = (e(b, t), e(t, a), e(a, b));
            let area = w0 + w1 + w2;
            let inside = if area > 0.0 {
                w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0
            } else if area < 0.0 {
                w0 <= 0.0 && w1 <= 0.0 && w2 <= 0.0
            } else {
                false
            };
            if !inside {
                continue;
            }
            let z = (w0 * a.z + w1 * b.z + w2 * t.z) / area;
            if z > p.z {
                winding += if area > 0.0 { 1 } else { -1 };
            }
        }
        winding > 0
    }

    /// [`Self::contains`] for many points, in parallel.
    pub fn contains_all(&self, points: &[Point3]) -> Vec<bool> {
        points.par_iter().map(|p| self.contains(p)).collect()
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Vector3;

    #[test]
    fn a_box_contains_its_inside_only() {
        let cube = TriMesh::cuboid(Vector3::new(0.5, 0.25, 0.1));
        let q = InsideTest::new(&cube);
        assert!(q.contains(&Point3::new(0.0, 0.0, 0.0)));
        assert!(q.contains(&Point3::new(0.49, -0.24, 0.09)));
        assert!(!q.contains(&Point3::new(0.0, 0.0, 0.11)));
        assert!(!q.contains(&Point3::new(0.0, 0.3, 0.0)));
        assert!(!q.contains(&Point3::new(0.6, 0.0, 0.0)));
        // On a face diagonal of the triangulation, where two triangles meet.
        assert!(q.contains(&Point3::new(0.25, 0.125, -0.05)));
        let flipped = TriMesh {
            vertices: cube.vertices.clone(),
            triangles: cube.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        };
        assert!(!InsideTest::new(&flipped).contains(&Point3::origin()));
    }
}
