//! The objects' surfaces of a scene, for drawing contact points and casting rays through an
//! object to its far side.

use rand::Rng;
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::parry::shape::TriMesh as ParryMesh;

use super::GraspError;
use crate::math::{Isometry3, Point3, Real, Vector3, to_glam_point, to_glam_vector};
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
    mesh: ParryMesh,
    /// Outward unit normal of every triangle, object frame.
    normals: Vec<Vector3>,
    /// Cumulative triangle areas, for area-weighted draws.
    cumulative: Vec<Real>,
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
            let mut normals = Vec::with_capacity(m.triangles.len());
            let mut areas = Vec::with_capacity(m.triangles.len());
            let mut acc = 0.0;
            for t in 0..m.triangles.len() {
                let [a, b, c] = m.triangle(t);
                let n = (b - a).cross(&(c - a));
                let area = 0.5 * n.norm();
                acc += area;
                areas.push(acc);
                normals.push(if area > 0.0 { n / (2.0 * area) } else { Vector3::z() });
            }
            let verts = m.vertices.iter().map(to_glam_point).collect();
            let mesh = ParryMesh::new(verts, m.triangles.clone()).map_err(|_| bad())?;
            if acc <= 0.0 {
                return Err(bad());
            }
            total += acc;
            cumulative.push(total);
            surfaces.push(Surface { pose: o.pose, mesh, normals, cumulative: areas });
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
        let t = pick(&s.cumulative, rng);
        let (mut u, mut v): (Real, Real) = (rng.random(), rng.random());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let tri = s.mesh.triangle(t as u32);
        let [a, b, c] = [tri.a, tri.b, tri.c].map(|p| Point3::new(p.x as Real, p.y as Real, p.z as Real));
        let local = a + (b - a) * u + (c - a) * v;
        SurfacePoint { object, point: s.pose * local, normal: s.pose.rotation * s.normals[t] }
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
