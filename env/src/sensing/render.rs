//! Exact depth, instance masks and shaded pictures by ray casting the scene's meshes (parry BVH,
//! rows in parallel with rayon). Headless: no GL, no display.

use rapier3d::math::Vector as GVec;
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::parry::shape::TriMesh as ParryMesh;
use rayon::prelude::*;

use super::{Camera, RgbImage, SensingError};
use crate::math::{Point3, Real, Vector3, to_glam_point, to_glam_vector};
use crate::mesh::TriMesh;
use crate::scene::Scene;

/// Mask value of pixels whose ray hits nothing.
pub const BACKGROUND_ID: u16 = 0;
/// Mask value of the table. Objects are index + 1, so they count up from 1 and never reach it.
pub const TABLE_ID: u16 = u16::MAX;
/// Thickness of the rendered table slab under the plane z = 0, m.
pub const TABLE_THICKNESS: Real = 0.02;
/// Rays stop after this z-depth, m; farther surfaces read as no hit.
pub const MAX_DEPTH: f32 = 100.0;

/// One rendered view: z-depth and instance mask, row-major, `width × height`.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthView {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Camera-frame z of the first surface hit, m; 0 where nothing is hit.
    pub depth: Vec<f32>,
    /// Instance id per pixel: [`BACKGROUND_ID`], [`TABLE_ID`] or object index + 1.
    pub mask: Vec<u16>,
}

/// The scene's surfaces in world coordinates, indexed for ray casting. Build once, render many
/// cameras; it holds no reference to the scene, so it also works for replicas and edited scenes.
pub struct Renderer {
    shapes: Vec<ParryMesh>,
    ids: Vec<u16>,
    bvh: Bvh,
}

impl Renderer {
    /// Indexes the table and every object of `scene` (at its pose).
    pub fn new(scene: &Scene) -> Result<Renderer, SensingError> {
        if scene.objects.len() >= TABLE_ID as usize {
            return Err(SensingError::parameter("scene.objects", scene.objects.len(), "must be fewer than 65535"));
        }
        let [hx, hy] = scene.table.half_extents;
        let t = TABLE_THICKNESS / 2.0;
        let table =
            TriMesh::cuboid(Vector3::new(hx, hy, t)).transformed(&crate::math::Isometry3::translation(0.0, 0.0, -t));
        let mut meshes = vec![(table, TABLE_ID)];
        for (i, o) in scene.objects.iter().enumerate() {
            meshes.push((o.model.mesh.transformed(&o.pose), i as u16 + 1));
        }
        Self::from_meshes(meshes)
    }

    /// Indexes world-frame meshes, each with the mask id it renders as.
    pub fn from_meshes(meshes: Vec<(TriMesh, u16)>) -> Result<Renderer, SensingError> {
        let mut shapes = Vec::with_capacity(meshes.len());
        let mut ids = Vec::with_capacity(meshes.len());
        for (k, (m, id)) in meshes.into_iter().enumerate() {
            let verts = m.vertices.iter().map(to_glam_point).collect();
            let shape = ParryMesh::new(verts, m.triangles)
                .map_err(|_| SensingError::parameter("mesh", k, "rejected by parry (empty or degenerate)"))?;
            shapes.push(shape);
            ids.push(id);
        }
        let leaves: Vec<Aabb> = shapes.iter().map(|s| s.local_aabb()).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &leaves);
        Ok(Renderer { shapes, ids, bvh })
    }

    /// Nearest hit along `origin + t·dir` for t ≤ `max_t`: (shape index, t).
    fn cast(&self, ray: &Ray, max_t: f32) -> Option<(usize, f32)> {
        self.bvh
            .cast_ray(ray, max_t, |i, best| self.shapes[i as usize].cast_local_ray(ray, best, true))
            .map(|(i, t)| (i as usize, t))
    }

    /// World rays of one image row: origin and per-pixel directions whose camera-frame z is 1.
    fn row_rays(camera: &Camera, v: usize) -> impl Iterator<Item = Ray> + '_ {
        let origin = to_glam_point(&camera.position());
        let k = camera.intrinsics;
        (0..k.width).map(move |u| {
            let d = camera.extrinsics.rotation * k.pixel_ray(u as Real, v as Real);
            Ray::new(origin, to_glam_vector(&d))
        })
    }

    /// Renders z-depth and the instance mask. Any valid camera gets a well-defined image: one
    /// looking away from everything renders all zeros.
    pub fn render(&self, camera: &Camera) -> Result<DepthView, SensingError> {
        camera.validate(0)?;
        let (w, h) = (camera.intrinsics.width, camera.intrinsics.height);
        let mut depth = vec![0f32; w * h];
        let mut mask = vec![BACKGROUND_ID; w * h];
        depth.par_chunks_mut(w).zip(mask.par_chunks_mut(w)).enumerate().for_each(|(v, (drow, mrow))| {
            for (u, ray) in Self::row_rays(camera, v).enumerate() {
                if let Some((i, t)) = self.cast(&ray, MAX_DEPTH) {
                    drow[u] = t;
                    mrow[u] = self.ids[i];
                }
            }
        });
        Ok(DepthView { width: w, height: h, depth, mask })
    }

    /// A Lambert-shaded picture lit from the camera, coloured by instance (table grey,
    /// background white). For looking at, not for measuring.
    pub fn render_rgb(&self, camera: &Camera) -> Result<RgbImage, SensingError> {
        camera.validate(0)?;
        let (w, h) = (camera.intrinsics.width, camera.intrinsics.height);
        let mut data = vec![255u8; w * h * 3];
        data.par_chunks_mut(w * 3).enumerate().for_each(|(v, row)| {
            for (u, ray) in Self::row_rays(camera, v).enumerate() {
                let Some((i, t)) = self.cast(&ray, MAX_DEPTH) else { continue };
                let hit = self.shapes[i].cast_local_ray_and_get_normal(&ray, t * 1.0001 + 1e-6, true);
                let cos = hit.map_or(1.0, |hit| hit.normal.normalize().dot(ray.dir.normalize()).abs());
                let shade = 0.25 + 0.75 * cos;
                let base = instance_colour(self.ids[i]);
                for c in 0..3 {
                    row[3 * u + c] = (base[c] as f32 * shade).round().clamp(0.0, 255.0) as u8;
                }
            }
        });
        Ok(RgbImage { width: w, height: h, data })
    }

    /// Index of the object (scene order, table excluded) whose solid contains `p`, if any.
    ///
    /// A point is inside a closed, outward-wound mesh exactly when the first surface a ray from it
    /// meets is seen from behind, so one ray per object decides it.
    pub fn object_containing(&self, p: &Point3) -> Option<usize> {
        // An oblique direction, so the ray does not graze axis-aligned edges of boxes and cans.
        let dir = GVec::new(0.267_261_24, 0.534_522_5, 0.801_783_7);
        let ray = Ray::new(to_glam_point(p), dir);
        self.shapes.iter().zip(&self.ids).filter(|(_, id)| **id != TABLE_ID).find_map(|(s, id)| {
            let hit = s.cast_local_ray_and_get_normal(&ray, f32::MAX, false)?;
            let tri = s.triangle(hit.subshape);
            let n = (tri.b - tri.a).cross(tri.c - tri.a);
            (n.dot(dir) > 0.0).then_some(*id as usize - 1)
        })
    }
}

/// A fixed, distinct colour per instance id.
pub fn instance_colour(id: u16) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 10] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [188, 189, 34],
        [23, 190, 207],
        [127, 127, 127],
    ];
    match id {
        BACKGROUND_ID => [255, 255, 255],
        TABLE_ID => [200, 200, 200],
        _ => PALETTE[(id as usize - 1) % PALETTE.len()],
    }
}
