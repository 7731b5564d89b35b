//! Area-uniform random points on a mesh's surface, with the normals of their triangles.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::TriMesh;
use crate::math::{Point3, Real, Vector3};

/// `count` points drawn uniformly by area on `mesh`, each with its triangle's unit normal.
/// Deterministic for a given `seed`; empty when the mesh has no area.
pub fn sample_surface(mesh: &TriMesh, count: usize, seed: u64) -> (Vec<Point3>, Vec<Vector3>) {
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
    if total.is_nan() || total <= 0.0 {
        return (Vec::new(), Vec::new());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(count);
    let mut out_normals = Vec::with_capacity(count);
    for _ in 0..count {
        let r: Real = rng.random::<Real>() * total;
        let i = cumulative.partition_point(|&c| c <= r).min(cumulative.len() - 1);
        let [a, b, c] = mesh.triangle(i);
        let (u, v): (Real, Real) = (rng.random(), rng.random());
        let su = u.sqrt();
        points.push(Point3::from(a.coords * (1.0 - su) + b.coords * (su * (1.0 - v)) + c.coords * (su * v)));
        out_normals.push(normals[i]);
    }
    (points, out_normals)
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
