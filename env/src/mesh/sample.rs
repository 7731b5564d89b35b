//! Area-uniform random points on a mesh's surface, with the normals of their triangles.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::TriMesh;
use crate::math::{Point3, Real, Vector3};

/// A mesh's triangles indexed by area, for drawing points uniformly on its surface. It keeps
/// no reference to the mesh: pass the same mesh to [`AreaSampler::sample`].
#[derive(Clone, Debug)]
pub struct AreaSampler {
    cumulative: Vec<Real>,
    normals: Vec<Vector3>,
}

impl AreaSampler {
    /// Indexes `mesh`; `None` when it has no area.
    pub fn new(mesh: &TriMesh) -> Option<AreaSampler> {
        let mut cumulative = Vec::with_capacity(mesh.triangles.len());
        let mut normals = Vec::with_capacity(mesh.triangles.len());
        let mut total = 0.0;
        for i in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.triangle(i);
            let n = (b - a).cross(&(c - a));
            let area = 0.5 * n.norm();
            total += area;
            cumulative.push(total);
            normals.push(if area > 0.0 { n.normalize() } else { Vector3::z() });
        }
        (total > 0.0).then_some(AreaSampler { cumulative, normals })
    }

    /// The mesh's surface area.
    pub fn area(&self) -> Real {
        self.cumulative[self.cumulative.len() - 1]
    }

    /// A point drawn uniformly by area on `mesh` (the one indexed), with its triangle's unit normal.
    pub fn sample(&self, mesh: &TriMesh, rng: &mut impl Rng) -> (Point3, Vector3) {
        let r: Real = rng.random::<Real>() * self.area();
        let i = self.cumulative.partition_point(|&c| c <= r).min(self.cumulative.len() - 1);
        let [a, b, c] = mesh.triangle(i);
        let (u, v): (Real, Real) = (rng.random(), rng.random());
        let su = u.sqrt();
        (Point3::from(a.coords * (1.0 - su) + b.coords * (su * (1.0 - v)) + c.coords * (su * v)), self.normals[i])
    }
}

/// `count` points drawn uniformly by area on `mesh`, each with its triangle's unit normal.
/// Deterministic for a given `seed`; empty when the mesh has no area.
pub fn sample_surface(mesh: &TriMesh, count: usize, seed: u64) -> (Vec<Point3>, Vec<Vector3>) {
    let Some(sampler) = AreaSampler::new(mesh) else { return (Vec::new(), Vec::new()) };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count).map(|_| sampler.sample(mesh, &mut rng)).unzip()
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn points_lie_on_the_surface_and_repeat_by_seed() {
        let cube = TriMesh::cuboid(Vector3::new(0.1, 0.2, 0.3));
        let (p, n) = sample_surface(&cube, 1000, 5);
        assert_eq!(p.len(), 1000);
        for (p, n) in p.iter().zip(&n) {
            let on =
                (p.x.abs() - 0.1).abs() < 1e-12 || (p.y.abs() - 0.2).abs() < 1e-12 || (p.z.abs() - 0.3).abs() < 1e-12;
            assert!(on, "{p:?}");
            assert!((n.norm() - 1.0).abs() < 1e-12);
        }
        assert_eq!(sample_surface(&cube, 10, 5).0, sample_surface(&cube, 10, 5).0);
        assert_ne!(sample_surface(&cube, 10, 5).0, sample_surface(&cube, 10, 6).0);
    }
}
