//! Solids of revolution about the z axis, and their exact convex decomposition.

use std::f64::consts::TAU;

use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::mesh::TriMesh;

/// A profile in the `(r, z)` half plane: points at radius r from the z axis and height z, m.
pub(crate) type Profile = Vec<(Real, Real)>;

/// Vertex `j` of a ring of `segments` vertices with radius `r` at height `z`, as [`revolve`] lays it out.
pub(crate) fn ring_point(r: Real, z: Real, j: usize, segments: usize) -> Point3 {
    let a = TAU * j as Real / segments as Real;
    Point3::new(r * a.cos(), r * a.sin(), z)
}

/// Index in a [`revolve`]d mesh of column `j` of the ring of profile point `i` (not a pole).
pub(crate) fn revolve_index(i: usize, j: usize, segments: usize) -> u32 {
    debug_assert!(i > 0);
    (1 + (i - 1) * segments + j % segments) as u32
}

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
            vertices.extend((0..segments).map(|j| ring_point(r, z, j, segments)));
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
    let rings = |lo: usize, hi: usize| -> Vec<Point3> {
        outline[lo..=hi].iter().flat_map(|&(r, z)| (0..segments).map(move |j| ring_point(r, z, j, segments))).collect()
    };
    // Exact volume of the stack of polygonal frusta between outline[lo] and outline[hi].
    let band_volume = |lo: usize, hi: usize| -> Real {
        let k = (TAU / segments as Real).sin() * segments as Real / 2.0;
        (lo..hi)
            .map(|i| {
                let ((r0, z0), (r1, z1)) = (outline[i], outline[i + 1]);
                k * (z1 - z0) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0
            })
            .sum()
    };
    merge_runs(outline.len(), rings, band_volume, tolerance).into_iter().map(|(_, _, hull)| hull).collect()
}

/// Greedy convex merge of a chain of slices: slice `i` lies between boundaries `i` and `i + 1`.
///
/// A run `lo..hi` of boundaries grows while the hull of `points(lo, hi)` exceeds the true volume
/// `reference(lo, hi)` by at most `tolerance` (relative). Returns each run's boundaries and hull.
pub(crate) fn merge_runs(
    boundaries: usize,
    points: impl Fn(usize, usize) -> Vec<Point3>,
    reference: impl Fn(usize, usize) -> Real,
    tolerance: Real,
) -> Vec<(usize, usize, TriMesh)> {
    let mut runs = Vec::new();
    let mut lo = 0;
    while lo + 1 < boundaries {
        let mut hi = lo + 1;
        let mut hull = convex_hull(&points(lo, hi));
        while hi + 1 < boundaries {
            let longer = convex_hull(&points(lo, hi + 1));
            if longer.volume() > reference(lo, hi + 1) * (1.0 + tolerance) {
                break;
            }
            hull = longer;
            hi += 1;
        }
        runs.push((lo, hi, hull));
        lo = hi;
    }
    runs
}

/// `∫∫ r dA` over a simple polygon in the `(r, z)` half plane, signed by its winding.
///
/// Times `sin(2π / segments)` it is the volume one angular segment of [`revolve`] sweeps.
pub(crate) fn first_moment(polygon: &[(Real, Real)]) -> Real {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let ((r0, z0), (r1, z1)) = (polygon[i], polygon[(i + 1) % n]);
            (r0 + r1) * (r0 * z1 - r1 * z0)
        })
        .sum::<Real>()
        / 6.0
}

/// Exact-ish convex pieces of a revolved wall: angular sectors × profile bands.
///
/// `outer` and `inner` are paired `(r, z)` points along the two faces of the wall (same count),
/// so that band `i` is the quadrilateral `outer[i], outer[i+1], inner[i+1], inner[i]`. Bands are
/// merged while the hull overshoots the true wall by at most `tolerance`; each merged band is cut
/// into the fewest equal sectors (a divisor of `segments`) whose hull does the same. The overshoot
/// is where a hull's chord cuts into a concave face, so it bounds how far a piece pokes into a
/// cavity. Points on the axis (`r = 0`) are kept once, so a band that reaches the axis becomes
/// pie slices (or one disc).
pub(crate) fn wall_parts(
    outer: &[(Real, Real)],
    inner: &[(Real, Real)],
    segments: usize,
    tolerance: Real,
) -> Vec<TriMesh> {
    assert_eq!(outer.len(), inner.len());
    let sector_points = |lo: usize, hi: usize, m: usize| -> Vec<Point3> {
        let columns = if m == segments { segments } else { m + 1 };
        let mut pts = Vec::new();
        for &(r, z) in outer[lo..=hi].iter().chain(&inner[lo..=hi]) {
            if r < 1e-12 {
                pts.push(Point3::new(0.0, 0.0, z));
            } else {
                pts.extend((0..columns).map(|j| ring_point(r, z, j, segments)));
            }
        }
        pts
    };
    let true_volume = |lo: usize, hi: usize, m: usize| -> Real {
        let polygon: Vec<(Real, Real)> = outer[lo..=hi].iter().chain(inner[lo..=hi].iter().rev()).copied().collect();
        m as Real * (TAU / segments as Real).sin() * first_moment(&polygon).abs()
    };
    let mut parts = Vec::new();
    let runs = merge_runs(outer.len(), |lo, hi| sector_points(lo, hi, 1), |lo, hi| true_volume(lo, hi, 1), tolerance);
    for (lo, hi, single) in runs {
        let (m, sector) = (1..=segments)
            .rev()
            .filter(|m| segments.is_multiple_of(*m) && *m > 1)
            .map(|m| (m, convex_hull(&sector_points(lo, hi, m))))
            .find(|(m, hull)| hull.volume() <= true_volume(lo, hi, *m) * (1.0 + tolerance))
            .unwrap_or((1, single));
        // Every sector is the first one turned about z, so one hull serves them all.
        for k in 0..segments / m {
            let turn = Isometry3::rotation(Vector3::z() * (TAU * (k * m) as Real / segments as Real));
            parts.push(sector.transformed(&turn));
        }
    }
    parts
}

/// Profile points over a rim, from the outer wall top `(r_outer, z)` to the inner one
/// `(r_outer - thickness, z)`, both included: a half circle of `steps` (even) segments, or a flat
/// top when `steps` is 1.
pub(crate) fn rim_profile(r_outer: Real, thickness: Real, z: Real, steps: usize) -> Vec<(Real, Real)> {
    if steps <= 1 {
        return vec![(r_outer, z), (r_outer - thickness, z)];
    }
    let (c, rho) = (r_outer - thickness / 2.0, thickness / 2.0);
    (0..=steps)
        .map(|k| {
            let phi = std::f64::consts::PI * k as Real / steps as Real;
            (c + rho * phi.cos(), z + rho * phi.sin())
        })
        .collect()
}

/// The rim as paired outer and inner wall points for [`wall_parts`], without the rim's two end
/// points (which end the walls' own lists): the outer half of the arc, and the inner half in
/// the same upward order, meeting at the top.
pub(crate) fn rim_pairs(rim: &[(Real, Real)]) -> (Profile, Profile) {
    let k = rim.len() - 1;
    if k <= 1 {
        return (Vec::new(), Vec::new());
    }
    (rim[1..=k / 2].to_vec(), (k / 2..k).rev().map(|i| rim[i]).collect())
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
