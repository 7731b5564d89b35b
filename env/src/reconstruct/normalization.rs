//! Placement without pose estimation (the paper's Algorithm 2).

use nalgebra::Matrix4;

use super::ReconstructError;
use crate::math::{Point3, Real};
use crate::mesh::TriMesh;

/// The centring and scaling that takes an object cloud into the unit cube, and back.
///
/// `center` is the midpoint of the cloud's bounds and `scale` its largest extent, so the
/// normalized cloud spans `[-0.5, 0.5]` along its longest axis. The inverse,
/// `T_WO = [scale·I, center; 0, 1]`, is the object's pose in the replica.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalization {
    /// Midpoint of `bound_min` and `bound_max`, world frame, m.
    pub center: Point3,
    /// Largest extent of the bounds, m (> 0).
    pub scale: Real,
}

impl Normalization {
    /// The normalization of `points` (already outlier-filtered): bounds, midpoint, largest extent.
    pub fn of_cloud(points: &[Point3]) -> Result<Self, ReconstructError> {
        if points.is_empty() {
            return Err(ReconstructError::BadCloud { reason: "has no points".into() });
        }
        if let Some(p) = points.iter().find(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())) {
            return Err(ReconstructError::BadCloud {
                reason: format!("holds a non-finite point {:?}", [p.x, p.y, p.z]),
            });
        }
        let mut lo = points[0];
        let mut hi = points[0];
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let center = nalgebra::center(&lo, &hi);
        let scale = (hi - lo).max();
        if scale.is_nan() || scale <= 0.0 {
            return Err(ReconstructError::BadCloud { reason: format!("all {} points coincide", points.len()) });
        }
        Ok(Normalization { center, scale })
    }

    /// `(p − center) / scale`: world frame to the normalized frame.
    pub fn normalize(&self, p: &Point3) -> Point3 {
        Point3::from((p - self.center) / self.scale)
    }

    /// `T_WO · p`: normalized frame to world frame.
    pub fn to_world(&self, p: &Point3) -> Point3 {
        Point3::from(p.coords * self.scale + self.center.coords)
    }

    /// The homogeneous matrix `T_WO = [scale·I, center; 0, 1]`.
    pub fn matrix(&self) -> Matrix4<Real> {
        let mut m = Matrix4::identity() * self.scale;
        m[(3, 3)] = 1.0;
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.center.coords);
        m
    }

    /// `mesh_W = T_WO · mesh_O`.
    pub fn mesh_to_world(&self, mesh: &TriMesh) -> TriMesh {
        TriMesh {
            vertices: mesh.vertices.iter().map(|p| self.to_world(p)).collect(),
            triangles: mesh.triangles.clone(),
        }
    }

    /// The inverse of [`Self::mesh_to_world`].
    pub fn mesh_to_normalized(&self, mesh: &TriMesh) -> TriMesh {
        TriMesh {
            vertices: mesh.vertices.iter().map(|p| self.normalize(p)).collect(),
            triangles: mesh.triangles.clone(),
        }
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn matrix_maps_like_to_world() {
        let pts = [Point3::new(0.1, 0.2, 0.0), Point3::new(0.16, 0.22, 0.12)];
        let n = Normalization::of_cloud(&pts).unwrap();
        assert!((n.scale - 0.12).abs() < 1e-12);
        let q = Point3::new(0.3, -0.2, 0.5);
        let h = n.matrix() * q.to_homogeneous();
        assert!((Point3::from_homogeneous(h).unwrap() - n.to_world(&q)).norm() < 1e-12);
        assert!((n.to_world(&n.normalize(&pts[1])) - pts[1]).norm() < 1e-12);
        let z = n.normalize(&pts[1]).z;
        assert!((z - 0.5).abs() < 1e-12);
    }

    #[test]
    fn empty_and_coincident_clouds_are_refused() {
        assert!(Normalization::of_cloud(&[]).is_err());
        assert!(Normalization::of_cloud(&[Point3::origin(); 3]).is_err());
    }
}
