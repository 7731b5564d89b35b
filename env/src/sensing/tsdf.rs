//! Truncated signed distance fusion of posed depth into a cubic voxel grid, following Open3D's
//! `UniformTSDFVolume` (what VGN and GIGA use).
//!
//! # Layout
//! `tsdf` and `weight` hold `resolution³` values in C order `[x][y][z]`: index
//! `(x · res + y) · res + z`, z fastest, x the slowest (Open3D's `IndexOf`, and VGN's
//! `grid[i, j, k]`). Voxel (x, y, z) has its centre at `origin + (index + ½) · voxel`.
//!
//! # Values
//! `tsdf` is the projective distance along each camera ray divided by the truncation distance,
//! clamped to [−1, 1]: **positive in front of the surface (free space), negative behind it**,
//! weighted-averaged over views. Unobserved voxels have weight 0 (and tsdf 0).
//! [`Tsdf::vgn_grid`] gives VGN's network input: (tsdf + 1)/2 ∈ (0.01, 0.99) where observed
//! and |tsdf| < 0.98, else 0; the surface is at 0.5.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::npz::{NpyArray, npz_bytes};
use super::{Camera, PointCloud, SensingError};
use crate::math::{Point3, Real, Vector3};

/// Version of the TSDF `.npz` layout, stored as its `format_version` entry.
pub const TSDF_FORMAT_VERSION: i64 = 1;

/// Grid placement and fusion knobs; the defaults are VGN's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TsdfParams {
    /// Minimum corner of the cube, m (default (−0.15, −0.15, −0.05): centred over the table
    /// centre, floor 5 cm below the table top, as in VGN).
    pub origin: [Real; 3],
    /// Edge of the cube, m (default 0.30, > 0).
    pub size: Real,
    /// Voxels per edge (default 40, range 1-1024).
    pub resolution: usize,
    /// Truncation distance in voxels (default 4, > 0).
    pub truncation_voxels: Real,
    /// Depth beyond this is ignored, m (default 2.0, > 0).
    pub depth_trunc: Real,
}

impl Default for TsdfParams {
    fn default() -> Self {
        TsdfParams {
            origin: [-0.15, -0.15, -0.05],
            size: 0.30,
            resolution: 40,
            truncation_voxels: 4.0,
            depth_trunc: 2.0,
        }
    }
}

impl TsdfParams {
    /// A cube of edge `size` centred on `centre` at `resolution` voxels, other knobs default.
    pub fn centred(centre: Point3, size: Real, resolution: usize) -> Self {
        let h = size / 2.0;
        TsdfParams { origin: [centre.x - h, centre.y - h, centre.z - h], size, resolution, ..Default::default() }
    }

    /// Checks every knob against its range.
    pub fn validate(&self) -> Result<(), SensingError> {
        if !(1..=1024).contains(&self.resolution) {
            return Err(SensingError::parameter("tsdf.resolution", self.resolution, "must be in 1..=1024"));
        }
        for (field, v) in [
            ("tsdf.size", self.size),
            ("tsdf.truncation_voxels", self.truncation_voxels),
            ("tsdf.depth_trunc", self.depth_trunc),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SensingError::parameter(field, v, "must be finite and > 0"));
            }
        }
        if self.origin.iter().any(|v| !v.is_finite()) {
            return Err(SensingError::parameter("tsdf.origin", format!("{:?}", self.origin), "must be finite"));
        }
        Ok(())
    }
}

/// A TSDF volume: see the module docs for layout and sign.
#[derive(Clone, Debug, PartialEq)]
pub struct Tsdf {
    /// The grid this volume covers.
    pub params: TsdfParams,
    /// Normalised signed distance per voxel, [−1, 1].
    pub tsdf: Vec<f32>,
    /// Number of views that updated each voxel (0 = unobserved).
    pub weight: Vec<f32>,
}

impl Tsdf {
    /// An empty (unobserved) volume.
    pub fn new(params: TsdfParams) -> Result<Tsdf, SensingError> {
        params.validate()?;
        let n = params.resolution.pow(3);
        Ok(Tsdf { params, tsdf: vec![0.0; n], weight: vec![0.0; n] })
    }

    /// Edge of one voxel, m.
    pub fn voxel_size(&self) -> Real {
        self.params.size / self.params.resolution as Real
    }

    /// Flat index of voxel (x, y, z).
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        (x * self.params.resolution + y) * self.params.resolution + z
    }

    /// World centre of voxel (x, y, z).
    pub fn voxel_centre(&self, x: usize, y: usize, z: usize) -> Point3 {
        let (o, s) = (self.params.origin, self.voxel_size());
        Point3::new(o[0] + (x as Real + 0.5) * s, o[1] + (y as Real + 0.5) * s, o[2] + (z as Real + 0.5) * s)
    }

    /// Fuses one depth view (m, row-major; 0, non-finite or beyond `depth_trunc` = no measurement).
    /// Voxel centres project to the nearest pixel, and the signed distance is measured along the
    /// pixel's ray, both as in Open3D (single precision too).
    pub fn integrate(&mut self, depth: &[f32], camera: &Camera) -> Result<(), SensingError> {
        self.integrate_views(&[depth], std::slice::from_ref(camera))
    }

    /// Fuses several views in one pass over the voxels: the same values as calling
    /// [`Self::integrate`] on each view in order, since every voxel still takes the views in
    /// that order. Slabs of constant x run in parallel.
    pub fn integrate_views(&mut self, depths: &[&[f32]], cameras: &[Camera]) -> Result<(), SensingError> {
        if depths.len() != cameras.len() {
            return Err(SensingError::Shape { what: "depth views".into(), expected: cameras.len(), got: depths.len() });
        }
        let res = self.params.resolution;
        let voxel = self.voxel_size() as f32;
        let o = self.params.origin.map(|v| v as f32);
        let mut views = Vec::with_capacity(cameras.len());
        for (i, (depth, camera)) in depths.iter().zip(cameras).enumerate() {
            camera.validate(i)?;
            let k = camera.intrinsics;
            if depth.len() != k.pixels() {
                return Err(SensingError::Shape {
                    what: format!("depth image {i}"),
                    expected: k.pixels(),
                    got: depth.len(),
                });
            }
            views.push(ViewProjection::new(depth, camera));
        }
        let trunc = (self.params.truncation_voxels * self.voxel_size()) as f32;
        let depth_trunc = self.params.depth_trunc as f32;
        self.tsdf.par_chunks_mut(res * res).zip(self.weight.par_chunks_mut(res * res)).enumerate().for_each(
            |(x, (ts, ws))| {
                let px = 0.5 * voxel + voxel * x as f32 + o[0];
                for y in 0..res {
                    let py = 0.5 * voxel + voxel * y as f32 + o[1];
                    let (ts, ws) = (&mut ts[y * res..(y + 1) * res], &mut ws[y * res..(y + 1) * res]);
                    for view in &views {
                        // Camera coordinates along the column: c(z) = base + z · step.
                        let m = &view.m;
                        let pz = 0.5 * voxel + o[2];
                        let base: [f32; 3] =
                            std::array::from_fn(|r| m[r][0] * px + m[r][1] * py + m[r][2] * pz + m[r][3]);
                        let step: [f32; 3] = std::array::from_fn(|r| m[r][2] * voxel);
                        // Conversions go through i32, one instruction each way where usize takes
                        // several; every value here is a small non-negative index.
                        for z in 0..res {
                            let zf = z as i32 as f32;
                            let c = [base[0] + zf * step[0], base[1] + zf * step[1], base[2] + zf * step[2]];
                            if c[2] <= 0.0 {
                                continue;
                            }
                            let inv = 1.0 / c[2];
                            let uf = c[0] * view.fx * inv + view.cx + 0.5;
                            let vf = c[1] * view.fy * inv + view.cy + 0.5;
                            if !(uf >= 1e-4 && uf < view.safe_w && vf >= 1e-4 && vf < view.safe_h) {
                                continue;
                            }
                            let (u, v) = (uf as i32, vf as i32);
                            let d = view.depth[v as usize * view.width + u as usize];
                            if !(d > 0.0 && d <= depth_trunc) {
                                continue;
                            }
                            let (ru, rv) = ((u as f32 - view.cx) / view.fx, (v as f32 - view.cy) / view.fy);
                            let sdf = (d - c[2]) * (1.0 + ru * ru + rv * rv).sqrt();
                            if sdf > -trunc {
                                let t = (sdf / trunc).min(1.0);
                                ts[z] = (ts[z] * ws[z] + t) / (ws[z] + 1.0);
                                ws[z] += 1.0;
                            }
                        }
                    }
                }
            },
        );
        Ok(())
    }

    /// VGN's network input, same layout: (tsdf + 1)/2 where observed and |tsdf| < 0.98, else 0.
    pub fn vgn_grid(&self) -> Vec<f32> {
        self.tsdf
            .iter()
            .zip(&self.weight)
            .map(|(&t, &w)| if w != 0.0 && (-0.98..0.98).contains(&t) { t * 0.5 + 0.5 } else { 0.0 })
            .collect()
    }

    /// The `.npz` bytes: `tsdf`, `weight` and `vgn_grid` as (R,R,R) float32 in the `[x][y][z]`
    /// layout, `origin` (3,) and `voxel_size` () float64, the surface cloud as `surface_points`
    /// and `surface_normals` (N,3) float64, and `format_version` int64.
    pub fn to_npz_bytes(&self) -> Result<Vec<u8>, SensingError> {
        let r = self.params.resolution;
        let surf = self.surface_points();
        let flat = |v: &[Point3]| v.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>();
        let normals: Vec<f64> = surf.normals.iter().flat_map(|n| [n.x, n.y, n.z]).collect();
        npz_bytes(&[
            ("format_version", NpyArray::from_i64(&[], &[TSDF_FORMAT_VERSION])),
            ("tsdf", NpyArray::from_f32(&[r, r, r], &self.tsdf)),
            ("weight", NpyArray::from_f32(&[r, r, r], &self.weight)),
            ("vgn_grid", NpyArray::from_f32(&[r, r, r], &self.vgn_grid())),
            ("origin", NpyArray::from_f64(&[3], &self.params.origin)),
            ("voxel_size", NpyArray::from_f64(&[], &[self.voxel_size()])),
            ("surface_points", NpyArray::from_f64(&[surf.len(), 3], &flat(&surf.points))),
            ("surface_normals", NpyArray::from_f64(&[surf.len(), 3], &normals)),
        ])
    }

    /// Writes [`Self::to_npz_bytes`] to `path` atomically.
    pub fn write_npz(&self, path: &std::path::Path) -> Result<(), SensingError> {
        let bytes = self.to_npz_bytes()?;
        crate::io::write_atomic(path, &bytes).map_err(|e| SensingError::io(path, e))
    }

    /// Voxels observed by at least one view.
    pub fn observed_voxels(&self) -> usize {
        self.weight.iter().filter(|&&w| w > 0.0).count()
    }

    /// Observed voxels within the truncation band (|tsdf| < 1).
    pub fn band_voxels(&self) -> usize {
        self.tsdf.iter().zip(&self.weight).filter(|&(&t, &w)| w > 0.0 && t.abs() < 1.0).count()
    }

    /// Surface points: every sign change between two observed, in-band voxel neighbours along x,
    /// y or z, placed by linear interpolation, with normals from the TSDF gradient (pointing into
    /// free space). Ordered by voxel index, then axis.
    pub fn surface_points(&self) -> PointCloud {
        let res = self.params.resolution;
        let s = self.voxel_size();
        let ok = |i: usize| self.weight[i] > 0.0 && self.tsdf[i].abs() < 0.98;
        let per_x: Vec<PointCloud> = (0..res)
            .into_par_iter()
            .map(|x| {
                let mut cloud = PointCloud::default();
                for y in 0..res {
                    for z in 0..res {
                        let i = self.index(x, y, z);
                        if !ok(i) {
                            continue;
                        }
                        let next = [
                            (x + 1 < res).then(|| self.index(x + 1, y, z)),
                            (y + 1 < res).then(|| self.index(x, y + 1, z)),
                            (z + 1 < res).then(|| self.index(x, y, z + 1)),
                        ];
                        for (axis, j) in next.into_iter().enumerate() {
                            let Some(j) = j.filter(|&j| ok(j)) else { continue };
                            let (t0, t1) = (self.tsdf[i] as Real, self.tsdf[j] as Real);
                            if t0 * t1 >= 0.0 {
                                continue;
                            }
                            let mut p = self.voxel_centre(x, y, z);
                            p[axis] += s * t0 / (t0 - t1);
                            cloud.points.push(p);
                            cloud.normals.push(self.gradient(x, y, z));
                        }
                    }
                }
                cloud
            })
            .collect();
        let mut out = PointCloud::default();
        for c in per_x {
            out.points.extend(c.points);
            out.normals.extend(c.normals);
        }
        out
    }

    /// Unit gradient of the TSDF at a voxel by central (or one-sided) differences.
    fn gradient(&self, x: usize, y: usize, z: usize) -> Vector3 {
        let res = self.params.resolution;
        let at = [x, y, z];
        let mut g = Vector3::zeros();
        for axis in 0..3 {
            let (mut lo, mut hi) = (at, at);
            lo[axis] = at[axis].saturating_sub(1);
            hi[axis] = (at[axis] + 1).min(res - 1);
            let (a, b) = (self.index(lo[0], lo[1], lo[2]), self.index(hi[0], hi[1], hi[2]));
            if hi[axis] > lo[axis] {
                g[axis] = (self.tsdf[b] - self.tsdf[a]) as Real / (hi[axis] - lo[axis]) as Real;
            }
        }
        g.try_normalize(1e-12).unwrap_or_else(Vector3::z)
    }
}

/// One view's world-to-pixel mapping in single precision, as Open3D integrates.
struct ViewProjection<'a> {
    depth: &'a [f32],
    /// Top three rows of the world-to-camera matrix.
    m: [[f32; 4]; 3],
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    width: usize,
    /// Largest valid rounded-pixel coordinates plus one, less a margin.
    safe_w: f32,
    safe_h: f32,
}

impl<'a> ViewProjection<'a> {
    fn new(depth: &'a [f32], camera: &Camera) -> Self {
        let k = camera.intrinsics;
        let m = camera.extrinsics.inverse().to_homogeneous().cast::<f32>();
        ViewProjection {
            depth,
            m: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
            fx: k.fx as f32,
            fy: k.fy as f32,
            cx: k.cx as f32,
            cy: k.cy as f32,
            width: k.width,
            safe_w: k.width as f32 - 1e-4,
            safe_h: k.height as f32 - 1e-4,
        }
    }
}
