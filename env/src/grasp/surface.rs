//! The objects' surfaces of a scene, for drawing contact points and casting rays through an
//! object to its far side.

use std::sync::Arc;

use rand::Rng;
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::parry::shape::TriMesh as ParryMesh;

use super::GraspError;
use crate::math::{Isometry3, Point3, Real, Vector3, to_glam_point, to_glam_vector};
use crate::mesh::AreaSampler;
use crate::objects::ObjectModel;
use crate::scene::Scene;

/// A point on an object's surface with its outward unit normal, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Index of the object in the scene.
    pub object: usize,
    /// The point, m.
    pub point: Point3,
    /// Outward unit normal.
    pub normal: Vector3,
}

struct Surface {
    pose: Isometry3,
    model: Arc<ObjectModel>,
    /// The mesh for ray casts, object frame.
    mesh: ParryMesh,
    area: AreaSampler,
}

/// Every object's surface in a scene, indexed for area-weighted point draws and ray casts.
/// Works on whatever meshes the scene carries, so ground truth and replicas alike.
pub struct ObjectSurfaces {
    surfaces: Vec<Surface>,
    /// Cumulative total area per object.
    cumulative: Vec<Real>,
}

impl ObjectSurfaces {
    /// Indexes every object of `scene` at its pose.
    pub fn new(scene: &Scene) -> Result<ObjectSurfaces, GraspError> {
        let mut surfaces = Vec::with_capacity(scene.objects.len());
        let mut cumulative = Vec::with_capacity(scene.objects.len());
        let mut total = 0.0;
        for (i, o) in scene.objects.iter().enumerate() {
            let m = &o.model.mesh;
            let bad = || GraspError::BadScene {
                scene: scene.id.clone(),
                reason: format!("object {i} ({}): its mesh has no usable triangles", o.model.id),
            };
            let area = AreaSampler::new(m).ok_or_else(bad)?;
            let verts = m.vertices.iter().map(to_glam_point).collect();
            let mesh = ParryMesh::new(verts, m.triangles.clone()).map_err(|_| bad())?;
            total += area.area();
            cumulative.push(total);
            surfaces.push(Surface { pose: o.pose, model: o.model.clone(), mesh, area });
        }
        if surfaces.is_empty() {
            return Err(GraspError::BadScene { scene: scene.id.clone(), reason: "it has no objects".into() });
        }
        Ok(ObjectSurfaces { surfaces, cumulative })
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.surfaces.len()
    }

    /// Whether there are no objects (never true for a built index).
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }

    /// A point drawn uniformly by area over all objects' surfaces.
    pub fn sample(&self, rng: &mut impl Rng) -> SurfacePoint {
        let object = pick(&self.cumulative, rng);
        self.sample_on(object, rng)
    }

    /// A point drawn uniformly by area over object `object`'s surface.
    pub fn sample_on(&self, object: usize, rng: &mut impl Rng) -> SurfacePoint {
        let s = &self.surfaces[object];
        let (local, normal) = s.area.sample(&s.model.mesh, rng);
        SurfacePoint { object, point: s.pose * local, normal: s.pose.rotation * normal }
    }

    /// Where a ray leaving `from` (on object `object`'s surface) along `dir` into the object
    /// first meets its surface again: the opposite contact of an antipodal pair. `None` when it
    /// escapes within `max_distance` m, as from a point on an open edge.
    pub fn far_side(&self, object: usize, from: &Point3, dir: &Vector3, max_distance: Real) -> Option<SurfacePoint> {
        let s = &self.surfaces[object];
        let inv = s.pose.inverse();
        let d = inv.rotation * dir.normalize();
        // Start a hair inside so the ray does not hit the triangle it leaves from.
        let start = inv * from + d * 1e-5;
        let ray = Ray::new(to_glam_point(&start), to_glam_vector(&d));
        let hit = s.mesh.cast_local_ray_and_get_normal(&ray, max_distance as f32, false)?;
        // Leaving a closed, outward surface, the outward normal points along the ray; parry
        // may report either side's normal.
        let n = Vector3::new(hit.normal.x as Real, hit.normal.y as Real, hit.normal.z as Real).normalize();
        let n = if n.dot(&d) < 0.0 { -n } else { n };
        let local = start + d * hit.time_of_impact as Real;
        Some(SurfacePoint { object, point: s.pose * local, normal: s.pose.rotation * n })
    }
}

/// Index drawn with probability proportional to the increments of `cumulative`.
fn pick(cumulative: &[Real], rng: &mut impl Rng) -> usize {
    let total = cumulative[cumulative.len() - 1];
    let x = rng.random::<Real>() * total;
    cumulative.partition_point(|&c| c <= x).min(cumulative.len() - 1)
}
