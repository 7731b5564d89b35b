//! Surface normals by principal component analysis of each point's nearest neighbours.

use super::NeighborGrid;
use crate::math::{Point3, Vector3};

/// Neighbours per normal when none is asked for: Open3D's default.
pub const NORMALS_K: usize = 30;

/// Normal of every point: the least-variance direction of its `k` nearest neighbours (self
/// included; Open3D's default k is 30). Points with fewer than 3 neighbours get +z, as in Open3D.
/// With `viewpoint`, each normal is flipped to face it (a camera centre); otherwise the sign is
/// the eigen solver's.
pub fn estimate_normals(points: &[Point3], k: usize, viewpoint: Option<Point3>) -> Vec<Vector3> {
    NeighborGrid::for_knn(points, k).map_self_knn(k, |i, nn| {
        let n = if nn.len() < 3 { Vector3::z() } else { least_variance_direction(points, nn) };
        match viewpoint {
            Some(v) if n.dot(&(v - points[i])) < 0.0 => -n,
            _ => n,
        }
    })
}

fn least_variance_direction(points: &[Point3], neighbours: &[(f64, u32)]) -> Vector3 {
    let m = neighbours.len() as f64;
    let mean = neighbours.iter().fold(Vector3::zeros(), |acc, (_, i)| acc + points[*i as usize].coords) / m;
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for (_, i) in neighbours {
        let d = points[*i as usize].coords - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / m);
    let imin = eig.eigenvalues.imin();
    let n = eig.eigenvectors.column(imin).into_owned();
    n.try_normalize(1e-300).unwrap_or_else(Vector3::z)
}
