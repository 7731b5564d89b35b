//! The reconstruct stage: an observed scene in, its replica (the scene format) and a report out.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::StageError;
use crate::mesh::{ShapeMetrics, ShapeMetricsParams};
use crate::objects::{ObjectModel, ObjectSet, ObjectSetParams, Split};
use crate::reconstruct::{
    OccupancyModel, OccupancySample, OccupancySampleParams, ReconstructParams, RetrievalDatabase, ShapeMethod,
    StageSeconds, occupancy_samples, reconstruct_scene,
};
use crate::scene::{Scene, SceneSource, load_scene, load_scene_dir, save_scene};
use crate::sensing::{Observation, ObserveParams, observe_scene};

/// Which reconstruction builds each object's shape, by its command-line name.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReconstructMethod {
    /// A learned occupancy model through MISE (the paper's ConvONet), under its name.
    Learned(String),
    /// The best-fitting database mesh of the same category.
    Retrieval,
    /// The scene's own meshes: the oracle.
    GroundTruth,
    /// The convex hull of each object's cloud.
    Hull,
}

impl ReconstructMethod {
    /// The names [`FromStr`] accepts.
    pub const NAMES: [&'static str; 4] = ["convonet", "retrieval", "gt", "hull"];
}

impl FromStr for ReconstructMethod {
    type Err = StageError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "convonet" => Ok(ReconstructMethod::Learned("convonet".into())),
            "retrieval" => Ok(ReconstructMethod::Retrieval),
            "gt" => Ok(ReconstructMethod::GroundTruth),
            "hull" => Ok(ReconstructMethod::Hull),
            other => Err(StageError::Argument {
                field: "method",
                value: format!("{other:?}"),
                reason: format!("expected one of {}", Self::NAMES.join(", ")),
            }),
        }
    }
}

/// Where the retrieval baseline's database comes from.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RetrievalSource {
    /// The objects of these scenes (default: none, the object set's train split instead).
    pub train_scenes: Option<PathBuf>,
    /// Without `train_scenes`: the first this many train-split objects of each category
    /// (default 8).
    pub per_category: usize,
}

impl Default for RetrievalSource {
    fn default() -> Self {
        RetrievalSource { train_scenes: None, per_category: 8 }
    }
}

/// Databases built in this process, by source: building one builds every object's mesh, which
/// takes seconds, and experiments reconstruct many scenes against the same one.
static DATABASES: Mutex<Vec<(RetrievalSource, Arc<RetrievalDatabase>)>> = Mutex::new(Vec::new());

/// The retrieval database of `source`, built once per process.
pub fn retrieval_database(source: &RetrievalSource) -> Result<Arc<RetrievalDatabase>, StageError> {
    if let Some((_, db)) = DATABASES.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|(k, _)| k == source) {
        return Ok(db.clone());
    }
    let models: Vec<ObjectModel> = match &source.train_scenes {
        Some(dir) => {
            let mut seen = BTreeMap::new();
            for s in load_scene_dir(dir)? {
                for o in &s.objects {
                    seen.entry(o.model.id.clone()).or_insert_with(|| (*o.model).clone());
                }
            }
            seen.into_values().collect()
        }
        None => {
            let set = ObjectSet::generate(&ObjectSetParams::default());
            let mut count = HashMap::new();
            let recipes: Vec<_> = set
                .split(Split::Train)
                .filter(|r| {
                    let c = count.entry(r.category()).or_insert(0usize);
                    *c += 1;
                    *c <= source.per_category
                })
                .collect();
            recipes.iter().map(|r| r.build()).collect::<Result<_, _>>()?
        }
    };
    let db = Arc::new(RetrievalDatabase::new(models.iter()));
    DATABASES.lock().unwrap_or_else(|e| e.into_inner()).push((source.clone(), db.clone()));
    Ok(db)
}

/// One replica to build: what `r2s2r reconstruct` takes.
#[derive(Clone, Debug)]
pub struct ReplicaJob {
    /// The observed scene's file: categories and materials, and the truth for `gt` and metrics.
    pub scene: PathBuf,
    /// An observation `.npz` of it, or `None` to observe it here with `observe`.
    pub observation: Option<PathBuf>,
    /// How a missing observation is made.
    pub observe: ObserveParams,
    /// The method.
    pub method: ReconstructMethod,
    /// MISE, simplification, decomposition and its cache.
    pub params: ReconstructParams,
    /// The retrieval database, for [`ReconstructMethod::Retrieval`].
    pub retrieval: RetrievalSource,
    /// Surface and volume samples of the per-object metrics; 0 = no metrics.
    pub metrics_points: usize,
    /// Where the replica's `.json` and `meshes/` go.
    pub out_dir: PathBuf,
}

/// One source object in the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectScore {
    /// The object's model id.
    pub object: String,
    /// Its category.
    pub category: String,
    /// Points of its cloud before filtering.
    pub cloud_points: usize,
    /// Whether the replica holds it.
    pub in_replica: bool,
    /// The method that built its replica: the one asked for, or `hull` where it fell back
    /// (absent when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Chamfer-L1 in units of the object's largest extent (with metrics; NaN when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chamfer_l1: Option<f64>,
    /// Volumetric IoU (with metrics; 0 when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iou: Option<f64>,
    /// F-score at 1 % of the largest extent (with metrics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fscore_1pct: Option<f64>,
    /// Normal consistency (with metrics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_consistency: Option<f64>,
}

/// What `reconstruct` built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReconstructReport {
    /// The replica's `.json`.
    pub replica: String,
    /// The source scene's id.
    pub scene: String,
    /// The method as the replica records it.
    pub method: String,
    /// Warnings and fallbacks.
    pub notes: Vec<String>,
    /// Occupancy queries made by MISE.
    pub evaluated: usize,
    /// Seconds in reconstruction (clouds, shape, decomposition; not observing, saving or scoring).
    pub seconds: f64,
    /// Each stage's own seconds.
    pub stage_seconds: StageSeconds,
    /// Per source object.
    pub objects: Vec<ObjectScore>,
}

/// Builds the replica of `job.scene` (the paper's Algorithm 1), writes it to `job.out_dir` in
/// the scene format, atomically, and scores each object when asked. `model` is the occupancy
/// model of a learned method.
pub fn build_replica(
    job: &ReplicaJob,
    model: Option<&mut dyn OccupancyModel>,
) -> Result<ReconstructReport, StageError> {
    let s = load_scene(&job.scene)?;
    let obs = match &job.observation {
        Some(p) => Observation::read_npz(p)?,
        None => observe_scene(&s, &job.observe)?,
    };
    let db;
    let mut method = match (&job.method, model) {
        (ReconstructMethod::GroundTruth, _) => ShapeMethod::GroundTruth,
        (ReconstructMethod::Hull, _) => ShapeMethod::Hull,
        (ReconstructMethod::Retrieval, _) => {
            db = retrieval_database(&job.retrieval)?;
            ShapeMethod::Retrieval(&db)
        }
        (ReconstructMethod::Learned(name), Some(model)) => ShapeMethod::Learned { name: name.clone(), model },
        (ReconstructMethod::Learned(name), None) => {
            return Err(StageError::Argument {
                field: "model",
                value: "none".into(),
                reason: format!("method {name} needs an occupancy model"),
            });
        }
    };
    let t0 = Instant::now();
    let (replica, report) = reconstruct_scene(&s, &obs, &mut method, &job.params)?;
    let seconds = t0.elapsed().as_secs_f64();
    let path = save_scene(&replica, &job.out_dir)?;
    let objects = score_objects(&s, &replica, &report, job.metrics_points);
    Ok(ReconstructReport {
        replica: path.display().to_string(),
        scene: s.id.clone(),
        method: match &replica.source {
            SceneSource::Replica { method, .. } => method.clone(),
            _ => String::new(),
        },
        notes: report.notes,
        evaluated: report.evaluated,
        seconds,
        stage_seconds: report.seconds,
        objects,
    })
}

/// Each source object's line of the report, with ConvONet's metrics against the truth when
/// `metrics_points` > 0.
fn score_objects(
    s: &Scene,
    replica: &Scene,
    report: &crate::reconstruct::ReplicaReport,
    metrics_points: usize,
) -> Vec<ObjectScore> {
    let mp = ShapeMetricsParams {
        surface_points: metrics_points,
        volume_points: metrics_points,
        ..ShapeMetricsParams::default()
    };
    s.objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut score = ObjectScore {
                object: o.model.id.clone(),
                category: o.category().to_string(),
                cloud_points: report.cloud_points[i],
                in_replica: report.replica_index[i].is_some(),
                method: report.methods[i].clone(),
                chamfer_l1: None,
                iou: None,
                fscore_1pct: None,
                normal_consistency: None,
            };
            if metrics_points > 0 {
                let truth = o.model.mesh.transformed(&o.pose);
                let m = match report.replica_index[i] {
                    Some(j) => {
                        let r = &replica.objects[j];
                        ShapeMetrics::compare(&r.model.mesh.transformed(&r.pose), &truth, &mp)
                    }
                    None => ShapeMetrics { chamfer_l1: f64::NAN, iou: 0.0, fscore: 0.0, normal_consistency: 0.0 },
                };
                score.chamfer_l1 = Some(m.chamfer_l1);
                score.iou = Some(m.iou);
                score.fscore_1pct = Some(m.fscore);
                score.normal_consistency = Some(m.normal_consistency);
            }
            score
        })
        .collect()
}

impl ReplicaJob {
    /// A job with the defaults for everything but the scene, the method and the output folder.
    pub fn new(scene: &Path, method: ReconstructMethod, out_dir: &Path) -> Self {
        ReplicaJob {
            scene: scene.to_path_buf(),
            observation: None,
            observe: ObserveParams::default(),
            method,
            params: ReconstructParams::default(),
            retrieval: RetrievalSource::default(),
            metrics_points: 0,
            out_dir: out_dir.to_path_buf(),
        }
    }
}

/// ConvONet training samples of every scene in the folder `scenes`: scene `k` is observed with
/// `observe` at seed `observe.seed + k`, and each object it shows well enough becomes one
/// sample. `done(k, n)` is called after each of the `n` scenes.
pub fn training_samples(
    scenes: &Path,
    observe: &ObserveParams,
    params: &OccupancySampleParams,
    done: &mut dyn FnMut(usize, usize),
) -> Result<Vec<OccupancySample>, StageError> {
    let scenes = load_scene_dir(scenes)?;
    let mut out = Vec::new();
    for (k, s) in scenes.iter().enumerate() {
        let seed_k = observe.seed.wrapping_add(k as u64);
        let obs = observe_scene(s, &ObserveParams { seed: seed_k, ..observe.clone() })?;
        out.extend(occupancy_samples(s, &obs, params, seed_k)?);
        done(k + 1, scenes.len());
    }
    Ok(out)
}
