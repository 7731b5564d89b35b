//! Solids of revolution about the z axis, and their exact convex decomposition.

use crate::math::{Point3, Real};
use crate::mesh::TriMesh;

/// Revolves a closed profile about z into a watertight mesh.
///
/// `profile` is a list of `(r, z)` points that starts and ends on the axis (`r = 0`) and has
/// `r > 0` in between. It is walked with the solid on its left, so the result winds outward.
/// Axis points become single pole vertices, so there are no slivers at the poles.
pub(crate) fn revolve(profile: &[(Real, Real)], segments: usize) -> TriMesh {
    assert!(profile.len() >= 3 && segments >= 3);
    let n = profile.len();
    let mut vertices = Vec::new();
    // Index of the first vertex of each profile point's ring (poles have one vertex).
    let mut ring_start = Vec::with_capacity(n);
    for (i, &(r, z)) in profile.iter().enumerate() {
        ring_start.push(vertices.len() as u32);
        if i == 0 || i == n - 1 {
            vertices.push(Point3::new(0.0, 0.0, z));
        } else {
            for j in 0..segments {
                let a = std::f64::consts::TAU * j as Real / segments as Real;
                vertices.push(Point3::new(r * a.cos(), r * a.sin(), z));
            }
        }
    }
    let s = segments as u32;
    let idx = |i: usize, j: u32| if i == 0 || i == n - 1 { ring_start[i] } else { ring_start[i] + j % s };
    let mut triangles = Vec::new();
    for i in 0..n - 1 {
        for j in 0..s {
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j));
            if a != b {
                triangles.push([a, b, c]);
            }
            if c != d {
                triangles.push([a, c, d]);
            }
        }
    }
    let mut mesh = TriMesh { vertices, triangles };
    if mesh.volume() < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    mesh
}

/// Convex pieces of a solid of revolution whose outer radius `r(z)` is a function of height.
///
/// `outline` is the outer silhouette as `(r, z)` from bottom to top with increasing z. Each band
/// between consecutive heights is a convex frustum; consecutive bands are merged while their
/// union stays convex to within `tolerance` (relative volume), so a plain cylinder is one piece.
pub(crate) fn revolve_parts(outline: &[(Real, Real)], segments: usize, tolerance: Real) -> Vec<TriMesh> {
    let ring = |r: Real, z: Real| -> Vec<Point3> {
        (0..segments)
            .map(|j| {
                let a = std::f64::consts::TAU * j as Real / segments as Real;
                Point3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    };
    let band_volume = |lo: usize, hi: usize| -> Real {
        // Exact volume of the stack of polygonal frusta between outline[lo] and outline[hi].
        let k = (std::f64::consts::TAU / segments as Real).sin() * segments as Real / 2.0;
        (lo..hi)
            .map(|i| {
                let ((r0, z0), (r1, z1)) = (outline[i], outline[i + 1]);
                k * (z1 - z0) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0
            })
            .sum()
    };
    let mut parts = Vec::new();
    let mut lo = 0;
    while lo + 1 < outline.len() {
        let mut hi = lo + 1;
        while hi + 1 < outline.len() {
            let pts: Vec<Point3> = (lo..=hi + 1).flat_map(|i| ring(outline[i].0, outline[i].1)).collect();
            let hull = convex_hull(&pts);
            if hull.volume() <= band_volume(lo, hi + 1) * (1.0 + tolerance) {
                hi += 1;
            } else {
                break;
            }
        }
        let pts: Vec<Point3> = (lo..=hi).flat_map(|i| ring(outline[i].0, outline[i].1)).collect();
        parts.push(convex_hull(&pts));
        lo = hi;
    }
    parts
}

/// Convex hull of a point set as a closed outward mesh (parry's quickhull).
pub(crate) fn convex_hull(points: &[Point3]) -> TriMesh {
    let pts: Vec<rapier3d::math::Vector> = points.iter().map(crate::math::to_glam_point).collect();
    let (v, i) = rapier3d::parry::transformation::convex_hull(&pts);
    TriMesh { vertices: v.iter().map(|p| Point3::new(p.x as Real, p.y as Real, p.z as Real)).collect(), triangles: i }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn revolved_cylinder_is_watertight_with_polygon_volume() {
        let m = revolve(&[(0.0, 0.0), (0.05, 0.0), (0.05, 0.1), (0.0, 0.1)], 32);
        let t = m.topology();
        assert!(t.is_watertight(), "{t:?}");
        assert_eq!(t.euler_characteristic, 2);
        let polygon_area = 0.5 * 32.0 * 0.05f64.powi(2) * (std::f64::consts::TAU / 32.0).sin();
        assert!((m.volume() - polygon_area * 0.1).abs() < 1e-9);
    }

    #[test]
    fn cylinder_is_one_part_and_a_waist_is_two() {
        let cyl = revolve_parts(&[(0.05, 0.0), (0.05, 0.05), (0.05, 0.1)], 24, 1e-3);
        assert_eq!(cyl.len(), 1);
        let waist = revolve_parts(&[(0.05, 0.0), (0.02, 0.05), (0.05, 0.1)], 24, 1e-3);
        assert_eq!(waist.len(), 2);
    }
}
