//! Exact depth, instance masks and shaded pictures of a scene's meshes, by pinhole
//! rasterization (see `raster`: the same answers as casting each pixel's ray, in rows of bands
//! in parallel with rayon). Headless: no GL, no display.

use std::borrow::Borrow;
use std::ops::Range;

use rayon::prelude::*;

use super::raster::{self, NO_HIT, rasterize, ray_triangle};
use super::{Camera, RgbImage, SensingError};
use crate::math::{Point3, Real, Vector3};
use crate::mesh::TriMesh;
use crate::scene::Scene;

pub use super::raster::MIN_DEPTH;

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

/// The scene's surfaces in world coordinates, as one triangle soup with a mask id per
/// triangle. Build once, render many cameras; it holds no reference to the scene, so it also
/// works for replicas and edited scenes.
pub struct Renderer {
    vertices: Vec<Point3>,
    triangles: Vec<[u32; 3]>,
    /// Mask id of each triangle.
    ids: Vec<u16>,
    /// The triangles of each input mesh, with its id.
    meshes: Vec<(Range<usize>, u16)>,
    /// Per mesh: its bounding box when it is closed and consistently wound (a union of solids),
    /// else `None`. From outside that box no ray can meet a back face first, so those are culled.
    solids: Vec<Option<(Point3, Point3)>>,
}

/// Every directed edge has exactly one reverse twin: a closed surface with consistent winding.
fn is_closed(triangles: &[[u32; 3]]) -> bool {
    // Key: the undirected edge, then its direction bit; twins sort next to each other.
    let mut edges: Vec<u64> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| ((a.min(b) as u64) << 33) | ((a.max(b) as u64) << 1) | (a > b) as u64)
        .collect();
    edges.sort_unstable();
    !edges.is_empty()
        && edges.len().is_multiple_of(2)
        && edges
            .chunks_exact(2)
            .all(|p| p[0] | 1 == p[1] && p[0] & 1 == 0 && (p[0] >> 33) != ((p[0] >> 1) & 0xffff_ffff))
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

    /// Indexes world-frame meshes, each with the mask id it renders as. A mesh with a
    /// non-finite vertex or an index past its vertices is refused, naming it.
    pub fn from_meshes<M: Borrow<TriMesh> + Sync>(
        meshes: impl IntoIterator<Item = (M, u16)>,
    ) -> Result<Renderer, SensingError> {
        let meshes: Vec<(M, u16)> = meshes.into_iter().collect();
        let total: usize = meshes.iter().map(|(m, _)| m.borrow().triangles.len()).sum();
        let mut r = Renderer {
            vertices: Vec::new(),
            triangles: Vec::with_capacity(total),
            ids: Vec::with_capacity(total),
            meshes: Vec::with_capacity(meshes.len()),
            solids: Vec::new(),
        };
        for (k, (m, id)) in meshes.iter().enumerate() {
            let (m, id) = (m.borrow(), *id);
            if m.vertices.iter().any(|p| !p.coords.iter().all(|c| c.is_finite())) {
                return Err(SensingError::parameter("mesh", k, "has a non-finite vertex"));
            }
            let n = m.vertices.len() as u32;
            if m.triangles.iter().any(|t| t.iter().any(|&i| i >= n)) {
                return Err(SensingError::parameter("mesh", k, "has a triangle index past its vertices"));
            }
            if r.vertices.len() + m.vertices.len() >= u32::MAX as usize {
                return Err(SensingError::parameter("mesh", k, "too many vertices in the scene (2^32)"));
            }
            let base = r.vertices.len() as u32;
            let start = r.triangles.len();
            r.triangles.extend(m.triangles.iter().map(|t| t.map(|i| i + base)));
            r.ids.extend(std::iter::repeat_n(id, m.triangles.len()));
            r.meshes.push((start..r.triangles.len(), id));
            r.vertices.extend_from_slice(&m.vertices);
        }
        r.solids = meshes
            .par_iter()
            .map(|(m, _)| {
                let m = m.borrow();
                is_closed(&m.triangles).then(|| m.aabb())
            })
            .collect();
        Ok(r)
    }

    /// Number of triangles indexed.
    pub fn triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Per pixel the first surface's depth and triangle, culling the back faces of solids the
    /// camera is outside of.
    fn rasterize(&self, camera: &Camera) -> raster::Raster {
        let eye = camera.position();
        let mut cull = vec![false; self.triangles.len()];
        for ((range, _), solid) in self.meshes.iter().zip(&self.solids) {
            let outside = solid.is_some_and(|(lo, hi)| (0..3).any(|a| eye[a] < lo[a] || eye[a] > hi[a]));
            cull[range.clone()].fill(outside);
        }
        rasterize(&self.vertices, &self.triangles, camera, MAX_DEPTH as f64, |t| cull[t])
    }

    /// Renders z-depth and the instance mask. Any valid camera gets a well-defined image: one
    /// looking away from everything renders all zeros.
    pub fn render(&self, camera: &Camera) -> Result<DepthView, SensingError> {
        camera.validate(0)?;
        let r = self.rasterize(camera);
        let mask = r.triangle.iter().map(|&t| if t == NO_HIT { BACKGROUND_ID } else { self.ids[t as usize] }).collect();
        let k = camera.intrinsics;
        Ok(DepthView { width: k.width, height: k.height, depth: r.depth, mask })
    }

    /// A Lambert-shaded picture lit from the camera, coloured by instance (table grey,
    /// background white). For looking at, not for measuring.
    pub fn render_rgb(&self, camera: &Camera) -> Result<RgbImage, SensingError> {
        camera.validate(0)?;
        let k = camera.intrinsics;
        let (w, h) = (k.width, k.height);
        let r = self.rasterize(camera);
        let mut data = vec![255u8; w * h * 3];
        for (i, &t) in r.triangle.iter().enumerate() {
            if t == NO_HIT {
                continue;
            }
            let [a, b, c] = self.triangles[t as usize].map(|v| self.vertices[v as usize]);
            let n = (b - a).cross(&(c - a));
            let d = camera.extrinsics.rotation * k.pixel_ray((i % w) as Real, (i / w) as Real);
            let cos = n.try_normalize(1e-300).map_or(1.0, |n| n.dot(&d.normalize()).abs());
            let shade = 0.25 + 0.75 * cos;
            let base = instance_colour(self.ids[t as usize]);
            for ch in 0..3 {
                data[3 * i + ch] = (base[ch] as f64 * shade).round().clamp(0.0, 255.0) as u8;
            }
        }
        Ok(RgbImage { width: w, height: h, data })
    }

    /// Index of the object (scene order, table excluded) whose solid contains `p`, if any.
    ///
    /// A point is inside a closed, outward-wound mesh exactly when the first surface a ray from it
    /// meets is seen from behind, so one ray per object decides it.
    pub fn object_containing(&self, p: &Point3) -> Option<usize> {
        // An oblique direction, so the ray does not graze axis-aligned edges of boxes and cans.
        let dir = [0.267_261_24, 0.534_522_5, 0.801_783_7];
        let origin = [p.x, p.y, p.z];
        self.meshes.iter().filter(|(_, id)| *id != TABLE_ID).find_map(|(range, id)| {
            let (mut best, mut back) = (f64::INFINITY, false);
            for t in &self.triangles[range.clone()] {
                let q = t.map(|v| {
                    let c = self.vertices[v as usize];
                    [c.x, c.y, c.z]
                });
                if let Some(s) = ray_triangle(&origin, &dir, &q).filter(|&s| s >= 0.0 && s < best) {
                    best = s;
                    let n = raster::triangle_normal(&q);
                    back = n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2] > 0.0;
                }
            }
            back.then_some(*id as usize - 1)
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
