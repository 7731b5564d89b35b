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

impl ObserveParams {
    /// Checks every setting that observing checks, without a scene: the cameras (the rig's or
    /// the explicit ones), the noise model's knobs and the level. A labelling run checks its
    /// training inputs' settings with this before any trial, not after all of them.
    pub fn validate(&self) -> Result<(), SensingError> {
        if self.cameras.is_empty() {
            for (i, c) in self.rig.cameras(self.intrinsics)?.iter().enumerate() {
                c.validate(i)?;
            }
        } else {
            for (i, c) in self.cameras.iter().enumerate() {
                c.validate(i)?;
            }
        }
        if !(0.0..=10.0).contains(&self.level) {
            return Err(SensingError::parameter("noise.level", self.level, "must be in [0, 10]"));
        }
        match &self.noise {
            NoiseModel::None => Ok(()),
            NoiseModel::Kinect(p) => p.validate(),
            NoiseModel::Gamma(p) => p.validate(),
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
    /// Id of the observed scene, when known (every observation `observe` writes carries it; a
    /// real capture may not): a command given a scene and an observation checks they match.
    pub scene: Option<String>,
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
    let mut obs =
        Observation { cameras: Vec::new(), depth: Vec::new(), masks: Vec::new(), scene: Some(scene.id.clone()) };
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
    /// and `extrinsics` (K,4,4, camera-to-world) float64, `format_version` int64, and `scene`
    /// (a unicode scalar, the observed scene's id) when known. All views must share one image
    /// size.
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
        let mut arrays = vec![
            ("format_version", NpyArray::from_i64(&[], &[OBSERVATION_FORMAT_VERSION])),
            ("depth", NpyArray::from_f32(&[k, h, w], &depth)),
            ("masks", NpyArray::from_u16(&[k, h, w], &masks)),
            ("intrinsics", NpyArray::from_f64(&[k, 3, 3], &intr)),
            ("extrinsics", NpyArray::from_f64(&[k, 4, 4], &extr)),
        ];
        if let Some(id) = &self.scene {
            arrays.push(("scene", NpyArray::from_str(id)));
        }
        npz_bytes(&arrays)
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
        let scene = match arrays.iter().find(|(n, _)| n == "scene") {
            None => None,
            Some((_, a)) => Some(a.to_str().ok_or_else(|| err("scene: not a unicode scalar".into()))?),
        };
        let mut obs = Observation { cameras: Vec::new(), depth: Vec::new(), masks: Vec::new(), scene };
        for i in 0..k {
            let k: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| iv[9 * i + 3 * r + c]));
            let t: [[f64; 4]; 4] = std::array::from_fn(|r| std::array::from_fn(|c| ev[16 * i + 4 * r + c]));
            obs.cameras.push(Camera::from_matrices(w, h, &k, &t, i).map_err(|e| err(e.to_string()))?);
            obs.depth.push(dv[i * n..(i + 1) * n].to_vec());
            obs.masks.push(mv[i * n..(i + 1) * n].to_vec());
        }
        obs.check_depth().map_err(|e| err(e.to_string()))?;
        Ok(obs)
    }

    /// Checks that every depth value is a measurement (finite, > 0) or 0 (none). An image of
    /// NaN gave a replica of no objects and exit 0; a real capture that marks holes with NaN
    /// must write 0 there.
    pub fn check_depth(&self) -> Result<(), SensingError> {
        for (v, d) in self.depth.iter().enumerate() {
            let w = self.cameras.get(v).map_or(1, |c| c.intrinsics.width.max(1));
            if let Some((i, z)) = d.iter().enumerate().find(|(_, z)| !(z.is_finite() && **z >= 0.0)) {
                let bad = d.iter().filter(|z| !(z.is_finite() && **z >= 0.0)).count();
                return Err(SensingError::BadFile {
                    path: "depth".into(),
                    reason: format!(
                        "view {v}, pixel (row {}, column {}): value {z} ({bad} such pixels); depth must be finite and >= 0 m (0 = no measurement)",
                        i / w,
                        i % w
                    ),
                });
            }
        }
        Ok(())
    }

    /// Checks that this observation can be of `scene` (id `scene_id`, `objects` objects): its
    /// recorded scene id, when it has one, is `scene_id`, and its masks name no object past the
    /// scene's last.
    pub fn check_scene(&self, scene_id: &str, objects: usize) -> Result<(), SensingError> {
        if let Some(id) = self.scene.as_deref().filter(|id| *id != scene_id) {
            return Err(SensingError::BadFile {
                path: "scene".into(),
                reason: format!("the observation is of scene {id:?}, not of {scene_id:?}"),
            });
        }
        let past = |&m: &u16| m != super::BACKGROUND_ID && m != super::TABLE_ID && m as usize > objects;
        if let Some(m) = self.masks.iter().flatten().find(|m| past(m)) {
            return Err(SensingError::BadFile {
                path: "masks".into(),
                reason: format!(
                    "instance id {m}, but scene {scene_id:?} has {objects} objects: the observation is of another scene"
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::sensing::CameraRig;

    /// One 640 × 480 view of the default rig, depth `z` everywhere, masks `mask` everywhere.
    fn observation(z: f32, mask: u16, scene: Option<&str>) -> Observation {
        let cameras = CameraRig::default().cameras(Intrinsics::default()).unwrap()[..1].to_vec();
        let n = cameras[0].intrinsics.pixels();
        Observation { cameras, depth: vec![vec![z; n]], masks: vec![vec![mask; n]], scene: scene.map(Into::into) }
    }

    #[test]
    fn regress_non_finite_depth_is_refused() {
        // An all-NaN depth image gave a replica of no objects and exit 0.
        for z in [f32::NAN, f32::INFINITY, -0.5] {
            let obs = observation(z, 1, None);
            let e = obs.check_depth().unwrap_err().to_string();
            assert!(e.contains("view 0, pixel (row 0, column 0)") && e.contains("307200 such pixels"), "{e}");
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("obs.npz");
            obs.write_npz(&path).unwrap();
            let e = Observation::read_npz(&path).unwrap_err().to_string();
            assert!(e.contains("obs.npz") && e.contains("finite"), "{e}");
        }
        observation(0.0, 1, None).check_depth().unwrap();
    }

    #[test]
    fn regress_observation_of_another_scene_is_refused() {
        let obs = observation(0.5, 3, Some("test_0001"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("obs.npz");
        obs.write_npz(&path).unwrap();
        let back = Observation::read_npz(&path).unwrap();
        assert_eq!(back.scene.as_deref(), Some("test_0001"));
        back.check_scene("test_0001", 3).unwrap();
        let e = back.check_scene("test_0000", 3).unwrap_err().to_string();
        assert!(e.contains("\"test_0001\", not of \"test_0000\""), "{e}");
        // Without an id (a real capture), the masks still tell: instance 3 in a 2-object scene.
        let e = observation(0.5, 3, None).check_scene("test_0000", 2).unwrap_err().to_string();
        assert!(e.contains("instance id 3") && e.contains("has 2 objects"), "{e}");
        observation(0.5, super::super::TABLE_ID, None).check_scene("test_0000", 2).unwrap();
    }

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
