//! The interface of a learned (or analytic) occupancy field conditioned on a point cloud.

use rapier3d::parry::query::PointQuery;
use rapier3d::parry::shape::TriMesh as ParryMesh;
use rayon::prelude::*;

use super::{Normalization, ReconstructError};
use crate::math::{Point3, Real, to_glam_point};
use crate::mesh::{InsideTest, TriMesh};

/// An occupancy network: encode one normalized object cloud, then answer batched queries.
///
/// Both calls work in the normalized frame of [`Normalization`]. `decode` returns one logit
/// per query point, in order; above MISE's threshold means occupied. A network needs only the
/// cloud; the normalization is passed too so that oracles can map back to the world.
pub trait OccupancyModel {
    /// Conditions the model on the normalized cloud of the next object.
    fn encode(&mut self, cloud: &[[f32; 3]], normalization: &Normalization);
    /// Logits of `points` under the last encoded cloud.
    fn decode(&mut self, points: &[[f32; 3]]) -> Vec<f32>;
}

/// The ground truth as an occupancy field: the signed distance to a known world-frame mesh
/// (positive inside) times `sharpness`, so that MISE's threshold crossing is interpolated to
/// within `|logit threshold| / sharpness` of the true surface. It is the oracle of the
/// Algorithm 2 round trip.
pub struct MeshOccupancy {
    inside: InsideTest,
    surface: ParryMesh,
    sharpness: Real,
    normalization: Option<Normalization>,
}

impl MeshOccupancy {
    /// A field for the world-frame, watertight `mesh`, in logits per metre of signed distance
    /// (`sharpness` > 0; 1e4 puts the τ = 0.2 surface 0.14 mm outside the mesh).
    pub fn new(mesh: &TriMesh, sharpness: Real) -> Result<Self, ReconstructError> {
        let v = mesh.vertices.iter().map(to_glam_point).collect();
        let surface = ParryMesh::new(v, mesh.triangles.clone())
            .map_err(|e| ReconstructError::Occupancy { reason: format!("ground-truth mesh: {e:?}") })?;
        Ok(MeshOccupancy { inside: InsideTest::new(mesh), surface, sharpness, normalization: None })
    }

    /// Logits of world-frame points.
    pub fn logits_world(&self, points: &[Point3]) -> Vec<f32> {
        points
            .par_iter()
            .map(|p| {
                let g = to_glam_point(p);
                let d = (self.surface.project_local_point(g, false).point - g).length() as Real;
                let sign = if self.inside.contains(p) { 1.0 } else { -1.0 };
                (sign * d * self.sharpness) as f32
            })
            .collect()
    }
}

impl OccupancyModel for MeshOccupancy {
    fn encode(&mut self, _cloud: &[[f32; 3]], normalization: &Normalization) {
        self.normalization = Some(*normalization);
    }

    fn decode(&mut self, points: &[[f32; 3]]) -> Vec<f32> {
        let n = self.normalization.expect("MeshOccupancy::decode before encode");
        let pts: Vec<Point3> =
            points.iter().map(|p| n.to_world(&Point3::new(p[0] as Real, p[1] as Real, p[2] as Real))).collect();
        self.logits_world(&pts)
    }
}
