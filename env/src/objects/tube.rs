//! Tubes swept through rings of equal size, and their convex decomposition.

use crate::math::{Point3, Real};
use crate::mesh::TriMesh;

use super::revolve::{convex_hull, merge_runs};

/// Triangles joining each ring to the next, rings given as vertex indices of equal count.
///
/// Quad `i` between rings `a` and `b` is `a[i], a[i+1], b[i+1], b[i]`; `flip` reverses every
/// triangle, for tubes whose rings run the other way round.
pub(crate) fn loft(rings: &[Vec<u32>], flip: bool) -> Vec<[u32; 3]> {
    let mut triangles = Vec::new();
    for pair in rings.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        assert_eq!(a.len(), b.len());
        let n = a.len();
        for i in 0..n {
            let k = (i + 1) % n;
            for t in [[a[i], a[k], b[k]], [a[i], b[k], b[i]]] {
                triangles.push(if flip { [t[0], t[2], t[1]] } else { t });
            }
        }
    }
    triangles
}

/// Convex pieces of a tube given by its rings of points: one hull per segment between
/// consecutive rings, with consecutive segments merged while their union stays convex to within
/// `tolerance` (relative volume), so straight runs become one piece.
pub(crate) fn tube_parts(rings: &[Vec<Point3>], tolerance: Real) -> Vec<TriMesh> {
    let points = |lo: usize, hi: usize| -> Vec<Point3> { rings[lo..=hi].concat() };
    let segment: Vec<Real> = (0..rings.len() - 1).map(|i| convex_hull(&points(i, i + 1)).volume()).collect();
    merge_runs(rings.len(), points, |lo, hi| segment[lo..hi].iter().sum(), tolerance)
        .into_iter()
        .map(|(_, _, hull)| hull)
        .collect()
}

#[cfg(test)]
mod test {
    use super::*;

    fn square(z: Real) -> Vec<Point3> {
        vec![Point3::new(0.0, 0.0, z), Point3::new(1.0, 0.0, z), Point3::new(1.0, 1.0, z), Point3::new(0.0, 1.0, z)]
    }

    #[test]
    fn straight_tube_is_one_piece_of_its_volume() {
        let rings: Vec<Vec<Point3>> = (0..4).map(|k| square(k as Real)).collect();
        let parts = tube_parts(&rings, 1e-3);
        assert_eq!(parts.len(), 1);
        assert!((parts[0].volume() - 3.0).abs() < 1e-6, "{}", parts[0].volume());
    }

    #[test]
    fn loft_of_capped_rings_is_closed() {
        // A square prism: two rings lofted, plus two caps, must close up.
        let vertices: Vec<Point3> = square(0.0).into_iter().chain(square(1.0)).collect();
        let mut triangles = loft(&[vec![0, 1, 2, 3], vec![4, 5, 6, 7]], false);
        triangles.extend([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7]]);
        let mesh = TriMesh { vertices, triangles };
        let t = mesh.topology();
        assert!(t.is_watertight(), "{t:?}");
        assert!((mesh.volume() - 1.0).abs() < 1e-12);
    }
}
