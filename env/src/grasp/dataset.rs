//! One label file per scene: the candidates in both representations, every trial, the labels,
//! where the scene came from, and the networks' training inputs rendered from it.

use std::path::Path;

use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;

use super::seeds::derive_seed;
use super::{Candidate, GraspError, LabelConfig, Labels, REASON_NAMES};
use crate::math::Point3;
use crate::scene::{Scene, SceneSource};
use crate::sensing::{NpyArray, Tsdf, TsdfParams, npz_bytes, observe_scene};

/// Version of the label `.npz` layout, stored as its `format_version` entry.
pub const LABELS_FORMAT_VERSION: i64 = 1;

/// What the networks train on, rendered from the labelled scene with the real observation's
/// rig and noise: a fused point cloud (Contact-GraspNet) and TSDF volumes (VGN).
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingInputs {
    /// Fused world-frame points, at most `cloud_points`, in view order.
    pub cloud: Vec<Point3>,
    /// Instance id of each point (object index + 1, or the table's id).
    pub cloud_ids: Vec<u16>,
    /// The scene-level TSDF.
    pub tsdf: Tsdf,
    /// One TSDF per object, centred on its bounding box (the paper's VGN evaluation grid).
    pub object_tsdfs: Vec<Tsdf>,
}

impl TrainingInputs {
    /// Observes `scene` as `config.observe` says (noise seeded from `seed`) and builds the inputs.
    pub fn render(scene: &Scene, config: &LabelConfig, seed: u64) -> Result<TrainingInputs, GraspError> {
        let mut observe = config.observe.clone();
        observe.seed = derive_seed(seed, 0x6f62_7365_7276, 0);
        let obs = observe_scene(scene, &observe)?;
        let (points, ids) = obs.fused_cloud()?;
        let (cloud, cloud_ids) = if config.cloud_points > 0 && points.len() > config.cloud_points {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, 0x0063_6c6f_7564, 0));
            let mut keep = sample(&mut rng, points.len(), config.cloud_points).into_vec();
            keep.sort_unstable();
            (keep.iter().map(|&i| points[i]).collect(), keep.iter().map(|&i| ids[i]).collect())
        } else {
            (points, ids)
        };
        let tsdf = obs.tsdf(&config.tsdf)?;
        let mut object_tsdfs = Vec::new();
        if config.object_tsdf_resolution > 0 {
            for o in &scene.objects {
                let (lo, hi) = o.model.mesh.transformed(&o.pose).aabb();
                let centre = nalgebra::center(&lo, &hi);
                let params = TsdfParams::centred(centre, config.object_tsdf_size, config.object_tsdf_resolution);
                object_tsdfs.push(obs.tsdf(&params)?);
            }
        }
        Ok(TrainingInputs { cloud, cloud_ids, tsdf, object_tsdfs })
    }
}

/// A labelled scene, as written to `labels.npz`.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelDataset {
    /// Id of the labelled scene (a replica's own id).
    pub scene_id: String,
    /// Where that scene came from: ground truth, rearranged, or a replica and its method.
    pub source: SceneSource,
    /// The gripper's name.
    pub gripper: String,
    /// The run's configuration.
    pub config: LabelConfig,
    /// The run's seed.
    pub seed: u64,
    /// The candidates, in slot order.
    pub candidates: Vec<Candidate>,
    /// Their trials and labels.
    pub labels: Labels,
    /// Rendered network inputs.
    pub inputs: TrainingInputs,
}

impl LabelDataset {
    /// The method that made the labelled scene: `ground_truth`, `rearranged` or the replica's.
    pub fn method(&self) -> String {
        match &self.source {
            SceneSource::GroundTruth => "ground_truth".into(),
            SceneSource::Rearranged { .. } => "rearranged".into(),
            SceneSource::Replica { method, .. } => method.clone(),
        }
    }

    /// Id of the observed scene a replica came from (its own id otherwise).
    pub fn source_scene(&self) -> String {
        match &self.source {
            SceneSource::GroundTruth => self.scene_id.clone(),
            SceneSource::Rearranged { scene } | SceneSource::Replica { scene, .. } => scene.clone(),
        }
    }

    /// The `.npz` bytes. Arrays: `poses` (N,4,4) f8 grasp frames; `widths` (N,) f8;
    /// `contacts` (N,2,3) f8; `approach`, `baseline` (N,3) f8; `object_ids` (N,) i8 object
    /// indices; `samplers` (N,) u1 (0 antipodal, 1 vgn); `labels` (N,) u1; `mean_success` (N,)
    /// f4; `trial_success`, `trial_reasons` (N,K) u1 with `reason_names`; `cloud_points`
    /// (M,3) f4 and `cloud_ids` (M,) u2; `tsdf` (R,R,R) f4 with `tsdf_origin` (3,) and
    /// `tsdf_voxel_size` f8; `object_tsdfs` (n,R',R',R') f4 with `object_tsdf_origins` (n,3);
    /// and the strings `scene_id`, `method`, `source_scene`, `gripper`, `config` (JSON), with
    /// `seed` and `format_version`. Grids are VGN's layout (`Tsdf::vgn_grid`), x-major.
    pub fn to_npz_bytes(&self) -> Result<Vec<u8>, GraspError> {
        let n = self.candidates.len();
        let k = self.labels.params.trials;
        let c = &self.candidates;
        let flat3 = |f: &dyn Fn(&Candidate) -> [f64; 3]| -> Vec<f64> { c.iter().flat_map(f).collect() };
        let poses: Vec<f64> =
            c.iter().flat_map(|c| c.pose().to_homogeneous().transpose().iter().copied().collect::<Vec<_>>()).collect();
        let contacts: Vec<f64> = c.iter().flat_map(|c| [c.contact, c.opposite]).flat_map(|p| [p.x, p.y, p.z]).collect();
        let cloud: Vec<f32> = self.inputs.cloud.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
        let grid = |t: &Tsdf| t.params.resolution;
        let r = grid(&self.inputs.tsdf);
        let ro = self.inputs.object_tsdfs.first().map_or(0, grid);
        let object_grids: Vec<f32> = self.inputs.object_tsdfs.iter().flat_map(|t| t.vgn_grid()).collect();
        let object_origins: Vec<f64> = self.inputs.object_tsdfs.iter().flat_map(|t| t.params.origin).collect();
        let config = serde_json::to_string(&self.config).expect("a label config serializes");
        let (scene_id, method, source, gripper) =
            (self.scene_id.as_str(), self.method(), self.source_scene(), self.gripper.as_str());
        let bytes = npz_bytes(&[
            ("format_version", NpyArray::from_i64(&[], &[LABELS_FORMAT_VERSION])),
            ("scene_id", NpyArray::from_str(scene_id)),
            ("method", NpyArray::from_str(&method)),
            ("source_scene", NpyArray::from_str(&source)),
            ("gripper", NpyArray::from_str(gripper)),
            ("config", NpyArray::from_str(&config)),
            ("seed", NpyArray::from_u64(&[], &[self.seed])),
            ("poses", NpyArray::from_f64(&[n, 4, 4], &poses)),
            ("widths", NpyArray::from_f64(&[n], &c.iter().map(|c| c.width).collect::<Vec<_>>())),
            ("contacts", NpyArray::from_f64(&[n, 2, 3], &contacts)),
            ("approach", NpyArray::from_f64(&[n, 3], &flat3(&|c| c.approach.into()))),
            ("baseline", NpyArray::from_f64(&[n, 3], &flat3(&|c| c.baseline.into()))),
            ("object_ids", NpyArray::from_i64(&[n], &c.iter().map(|c| c.object as i64).collect::<Vec<_>>())),
            ("samplers", NpyArray::from_u8(&[n], &c.iter().map(|c| c.sampler.code()).collect::<Vec<_>>())),
            ("labels", NpyArray::from_u8(&[n], &self.labels.labels)),
            ("mean_success", NpyArray::from_f32(&[n], &self.labels.mean_success)),
            ("trial_success", NpyArray::from_u8(&[n, k], &self.labels.trial_success())),
            ("trial_reasons", NpyArray::from_u8(&[n, k], &self.labels.reasons)),
            ("reason_names", NpyArray::from_strs(&[REASON_NAMES.len()], &REASON_NAMES)),
            ("cloud_points", NpyArray::from_f32(&[self.inputs.cloud.len(), 3], &cloud)),
            ("cloud_ids", NpyArray::from_u16(&[self.inputs.cloud_ids.len()], &self.inputs.cloud_ids)),
            ("tsdf", NpyArray::from_f32(&[r, r, r], &self.inputs.tsdf.vgn_grid())),
            ("tsdf_origin", NpyArray::from_f64(&[3], &self.inputs.tsdf.params.origin)),
            ("tsdf_voxel_size", NpyArray::from_f64(&[], &[self.inputs.tsdf.voxel_size()])),
            ("object_tsdfs", NpyArray::from_f32(&[self.inputs.object_tsdfs.len(), ro, ro, ro], &object_grids)),
            ("object_tsdf_origins", NpyArray::from_f64(&[self.inputs.object_tsdfs.len(), 3], &object_origins)),
        ])?;
        Ok(bytes)
    }

    /// Writes [`Self::to_npz_bytes`] to `path` atomically.
    pub fn write_npz(&self, path: &Path) -> Result<(), GraspError> {
        let bytes = self.to_npz_bytes()?;
        crate::io::write_atomic(path, &bytes).map_err(|source| GraspError::Io { path: path.into(), source })
    }
}
