//! Observing a scene: posed depth images and instance masks from a camera rig, with noise, and
//! their `.npz` file.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::npz::{NpyArray, npz_bytes, parse_npz};
use super::point_cloud::object_points;
use super::{
    Camera, CameraRig, Intrinsics, NoiseModel, PointCloud, Renderer, SensingError, Tsdf, TsdfParams, apply_noise,
    fuse_views, remove_statistical_outliers, view_seed,
};
use crate::math::Point3;
use crate::scene::Scene;

/// Version of the observation `.npz` layout, stored as its `format_version` entry.
pub const OBSERVATION_FORMAT_VERSION: i64 = 1;

/// Largest observation `.npz` read, bytes. One 640 × 480 camera takes 1.8 MB (float32 depth
/// and uint16 masks), so this holds over 500 such cameras; reading copies the data about three
/// times, which keeps a read under 4 GB of memory.
pub const MAX_OBSERVATION_BYTES: u64 = 1 << 30;

/// How to observe a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ObserveParams {
    /// Where the cameras stand (default: a ring of 6 at radius 0.6 m, height 0.5 m).
    pub rig: CameraRig,
    /// Intrinsics of every rig camera (default 640 × 480, fx = fy = 580).
    pub intrinsics: Intrinsics,
    /// Explicit cameras; when non-empty they replace the rig (default empty).
    pub cameras: Vec<Camera>,
    /// Depth noise (default none).
    pub noise: NoiseModel,
    /// Noise strength: 0 = none, 1 = the reference model (default 1, range 0-10).
    pub level: f64,
    /// Seed of the noise; view k uses [`view_seed`]`(seed, k)` (default 0).
    pub seed: u64,
}

impl Default for ObserveParams {
    fn default() -> Self {
        ObserveParams {
            rig: CameraRig::default(),
            intrinsics: Intrinsics::default(),
            cameras: Vec::new(),
            noise: NoiseModel::None,
            level: 1.0,
            seed: 0,
        }
    }
}

/// Posed depth images and instance masks of one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// One camera per view.
    pub cameras: Vec<Camera>,
    /// Per view, row-major z-depth, m; 0 = no measurement (nothing hit, or a noise hole).
    pub depth: Vec<Vec<f32>>,
    /// Per view, row-major instance ids ([`super::BACKGROUND_ID`], [`super::TABLE_ID`], object
    /// index + 1). These are the exact rendered masks; noise holes do not change them.
    pub masks: Vec<Vec<u16>>,
}

/// Checks that `camera` (number `index`) is usable on `scene`: it must see the table centre and
/// must not sit inside an object.
pub fn check_camera(renderer: &Renderer, camera: &Camera, index: usize) -> Result<(), SensingError> {
    camera.validate(index)?;
    let k = camera.intrinsics;
    let centre = camera.extrinsics.inverse_transform_point(&Point3::origin());
    let visible = camera.project(&Point3::origin()).is_some_and(|(u, v, _)| {
        (-0.5..k.width as f64 - 0.5).contains(&u) && (-0.5..k.height as f64 - 0.5).contains(&v)
    });
    if !visible {
        return Err(SensingError::LookingAway { camera: index, centre: [centre.x, centre.y, centre.z] });
    }
    if let Some(object) = renderer.object_containing(&camera.position()) {
        let p = camera.position();
        return Err(SensingError::CameraInsideObject {
            camera: index,
            position: [p.x, p.y, p.z],
            object,
            instance: object as u16 + 1,
        });
    }
    Ok(())
}

/// Renders every camera of `params` on `scene` and adds the noise; views render in parallel rows.
pub fn observe_scene(scene: &Scene, params: &ObserveParams) -> Result<Observation, SensingError> {
    let cameras =
        if params.cameras.is_empty() { params.rig.cameras(params.intrinsics)? } else { params.cameras.clone() };
    let renderer = Renderer::new(scene)?;
    let mut obs = Observation { cameras: Vec::new(), depth: Vec::new(), masks: Vec::new() };
    for (i, cam) in cameras.iter().enumerate() {
        check_camera(&renderer, cam, i)?;
        let view = renderer.render(cam)?;
        let depth =
            apply_noise(&view.depth, view.width, view.height, &params.noise, params.level, view_seed(params.seed, i))?;
        obs.cameras.push(*cam);
        obs.depth.push(depth);
        obs.masks.push(view.mask);
    }
    Ok(obs)
}

/// Knobs of per-object cloud extraction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectCloudParams {
    /// Voxel edge of the down-sampling before filtering, m; 0 = none (default 0, ≥ 0).
    pub voxel: f64,
    /// Neighbours of the statistical outlier test; 0 = no filtering (default 20).
    pub nb_neighbors: usize,
    /// Standard deviations above the mean neighbour distance that still count as inliers (default 2.0, > 0).
    pub std_ratio: f64,
}

impl Default for ObjectCloudParams {
    fn default() -> Self {
        ObjectCloudParams { voxel: 0.0, nb_neighbors: 20, std_ratio: 2.0 }
    }
}

impl Observation {
    /// Number of views.
    pub fn views(&self) -> usize {
        self.cameras.len()
    }

    /// All views fused into world points, with their mask ids.
    pub fn fused_cloud(&self) -> Result<(Vec<Point3>, Vec<u16>), SensingError> {
        fuse_views(&self.depth, &self.masks, &self.cameras)
    }

    /// One fused, filtered world-frame cloud per object (entry i is instance id i + 1); objects
    /// no view saw get empty clouds.
    pub fn object_clouds(&self, objects: usize, params: &ObjectCloudParams) -> Result<Vec<PointCloud>, SensingError> {
        object_points(&self.depth, &self.masks, &self.cameras, objects)?
            .into_par_iter()
            .map(|points| {
                let cloud = PointCloud::from_points(points);
                let cloud = if params.voxel > 0.0 { cloud.voxel_down_sample(params.voxel)? } else { cloud };
                if params.nb_neighbors == 0 {
                    return Ok(cloud);
                }
                Ok(cloud.select(&remove_statistical_outliers(&cloud.points, params.nb_neighbors, params.std_ratio)?))
            })
            .collect()
    }

    /// Fuses every view into a TSDF volume.
    pub fn tsdf(&self, params: &TsdfParams) -> Result<Tsdf, SensingError> {
        let mut tsdf = Tsdf::new(params.clone())?;
        let depths: Vec<&[f32]> = self.depth.iter().map(Vec::as_slice).collect();
        tsdf.integrate_views(&depths, &self.cameras)?;
        Ok(tsdf)
    }

    /// The `.npz` bytes: `depth` (K,H,W) float32, `masks` (K,H,W) uint16, `intrinsics` (K,3,3)
    /// and `extrinsics` (K,4,4, camera-to-world) float64, `format_version` int64. All views must
    /// share one image size.
    pub fn to_npz_bytes(&self) -> Result<Vec<u8>, SensingError> {
        let k = self.views();
        let (w, h) = self.cameras.first().map_or((0, 0), |c| (c.intrinsics.width, c.intrinsics.height));
        for (i, c) in self.cameras.iter().enumerate() {
            if (c.intrinsics.width, c.intrinsics.height) != (w, h) {
                return Err(SensingError::parameter("cameras", i, "all views of an npz must share one image size"));
            }
            for (what, len) in [("depth", self.depth.get(i).map(Vec::len)), ("masks", self.masks.get(i).map(Vec::len))]
            {
                if len != Some(w * h) {
                    return Err(SensingError::Shape {
                        what: format!("{what}[{i}]"),
                        expected: w * h,
                        got: len.unwrap_or(0),
                    });
                }
            }
        }
        let depth: Vec<f32> = self.depth.concat();
        let masks: Vec<u16> = self.masks.concat();
        let intr: Vec<f64> = self.cameras.iter().flat_map(|c| c.intrinsics.matrix().into_iter().flatten()).collect();
        let extr: Vec<f64> = self.cameras.iter().flat_map(|c| c.extrinsic_matrix().into_iter().flatten()).collect();
        npz_bytes(&[
            ("format_version", NpyArray::from_i64(&[], &[OBSERVATION_FORMAT_VERSION])),
            ("depth", NpyArray::from_f32(&[k, h, w], &depth)),
            ("masks", NpyArray::from_u16(&[k, h, w], &masks)),
            ("intrinsics", NpyArray::from_f64(&[k, 3, 3], &intr)),
            ("extrinsics", NpyArray::from_f64(&[k, 4, 4], &extr)),
        ])
    }

    /// Writes [`Self::to_npz_bytes`] to `path` atomically.
    pub fn write_npz(&self, path: &Path) -> Result<(), SensingError> {
        let bytes = self.to_npz_bytes().map_err(|e| match e {
            SensingError::Npz { reason, .. } => SensingError::Npz { path: path.display().to_string(), reason },
            e => e,
        })?;
        crate::io::write_atomic(path, &bytes).map_err(|e| SensingError::io(path, e))
    }

    /// Reads a file written by [`Self::write_npz`]: a regular file of at most
    /// [`MAX_OBSERVATION_BYTES`].
    pub fn read_npz(path: &Path) -> Result<Observation, SensingError> {
        let bytes = crate::io::read_regular(path, MAX_OBSERVATION_BYTES).map_err(|e| SensingError::io(path, e))?;
        Self::from_npz_bytes(path, &bytes)
    }

    /// Parses the bytes of an observation `.npz` (`path` names them in errors), as [`Self::read_npz`].
    pub fn from_npz_bytes(path: &Path, bytes: &[u8]) -> Result<Observation, SensingError> {
        let err = |reason: String| SensingError::Npz { path: path.display().to_string(), reason };
        let arrays = parse_npz(bytes).map_err(err)?;
        let get = |name: &str| {
            arrays.iter().find(|(n, _)| n == name).map(|(_, a)| a).ok_or_else(|| err(format!("no array '{name}'")))
        };
        let version = get("format_version")?.to_i64().and_then(|v| v.first().copied());
        if version != Some(OBSERVATION_FORMAT_VERSION) {
            return Err(err(format!("format_version {version:?}, this build reads {OBSERVATION_FORMAT_VERSION}")));
        }
        let depth = get("depth")?;
        let &[k, h, w] = depth.shape.as_slice() else {
            return Err(err(format!("depth has shape {:?}, not (K,H,W)", depth.shape)));
        };
        // With every side at least 1, K·H·W floats fit in the file, so no size below overflows.
        if k == 0 || h == 0 || w == 0 {
            return Err(err(format!(
                "depth has shape {:?}: an empty side (K, H and W must be at least 1)",
                depth.shape
            )));
        }
        let typed = |name: &str, a: Option<Vec<f64>>, n: usize| {
            a.filter(|v| v.len() == n).ok_or_else(|| err(format!("{name}: wrong dtype or size")))
        };
        let dv =
            depth.to_f32().filter(|v| v.len() == k * h * w).ok_or_else(|| err("depth: wrong dtype or size".into()))?;
        let mv = get("masks")?
            .to_u16()
            .filter(|v| v.len() == k * h * w)
            .ok_or_else(|| err("masks: wrong dtype or size".into()))?;
        let iv = typed("intrinsics", get("intrinsics")?.to_f64(), k * 9)?;
        let ev = typed("extrinsics", get("extrinsics")?.to_f64(), k * 16)?;
        let n = h * w;
        let mut obs = Observation { cameras: Vec::new(), depth: Vec::new(), masks: Vec::new() };
        for i in 0..k {
            let k: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| iv[9 * i + 3 * r + c]));
            let t: [[f64; 4]; 4] = std::array::from_fn(|r| std::array::from_fn(|c| ev[16 * i + 4 * r + c]));
            obs.cameras.push(Camera::from_matrices(w, h, &k, &t, i).map_err(|e| err(e.to_string()))?);
            obs.depth.push(dv[i * n..(i + 1) * n].to_vec());
            obs.masks.push(mv[i * n..(i + 1) * n].to_vec());
        }
        Ok(obs)
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn regress_observation_sides_are_checked_before_sizes_are_multiplied() {
        // (2^40, 0, 0) holds no data, so its shape matches the (empty) data; with K that large
        // and H·W = 0, sizes derived from K alone are not bounded by the file.
        let empty = |shape: &[usize]| NpyArray { descr: "<f4".into(), shape: shape.to_vec(), data: Vec::new() };
        let bytes = npz_bytes(&[
            ("format_version", NpyArray::from_i64(&[], &[OBSERVATION_FORMAT_VERSION])),
            ("depth", empty(&[1 << 40, 0, 0])),
        ])
        .unwrap();
        let e = Observation::from_npz_bytes(Path::new("o.npz"), &bytes).unwrap_err().to_string();
        assert!(e.contains("o.npz") && e.contains("[1099511627776, 0, 0]: an empty side"), "{e}");
    }
}
