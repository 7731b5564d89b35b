//! The label stage: a scene or replica file in, a label dataset `.npz` out; and the worker side
//! of a run whose chunks are computed elsewhere (Ray tasks).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::StageError;
use crate::grasp::{
    Candidate, LabelConfig, LabelDataset, Progress, REASON_NAMES, RunControl, label_candidates, label_scene,
};
use crate::gripper::GripperModel;
use crate::scene::load_scene;
use crate::sim::GraspWorld;

/// What a labelling run wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelReport {
    /// The `.npz` written.
    pub out: String,
    /// The labelled scene's id.
    pub scene: String,
    /// The method that made the labelled scene (`ground_truth`, `rearranged` or the replica's).
    pub method: String,
    /// The gripper's name.
    pub gripper: String,
    /// Candidates labelled.
    pub candidates: usize,
    /// Candidates asked for.
    pub requested: usize,
    /// Trials per candidate.
    pub trials: usize,
    /// Mean success at or above which a candidate is positive.
    pub threshold: f64,
    /// Positive candidates.
    pub positives: usize,
    /// Trials per outcome, by reason name.
    pub reasons: BTreeMap<String, usize>,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
    /// Milliseconds per labelled candidate.
    pub ms_per_labelled_grasp: f64,
    /// Threads the trials ran on.
    pub threads: usize,
}

impl LabelReport {
    /// The report of a finished run of `config` that wrote `data` to `out` in `seconds`.
    pub fn new(data: &LabelDataset, config: &LabelConfig, out: &Path, seconds: f64) -> Self {
        let n = data.candidates.len();
        let reasons = REASON_NAMES
            .iter()
            .enumerate()
            .map(|(code, name)| (name.to_string(), data.labels.reasons.iter().filter(|&&r| r as usize == code).count()))
            .collect();
        LabelReport {
            out: out.display().to_string(),
            scene: data.scene_id.clone(),
            method: data.method(),
            gripper: data.gripper.clone(),
            candidates: n,
            requested: config.candidates,
            trials: config.labels.trials,
            threshold: config.labels.threshold,
            positives: data.labels.labels.iter().filter(|&&l| l == 1).count(),
            reasons,
            seconds,
            ms_per_labelled_grasp: if n > 0 { 1e3 * seconds / n as f64 } else { 0.0 },
            threads: rayon::current_num_threads(),
        }
    }
}

/// Labels the scene or replica file `scene` with `gripper` and writes the dataset to `out`.
/// Finished chunks are kept in `OUT.partial/`, so a run that `control` stops resumes.
pub fn label_file(
    scene: &Path,
    gripper: &GripperModel,
    config: &LabelConfig,
    seed: u64,
    out: &Path,
    control: &mut dyn FnMut(Progress) -> RunControl,
) -> Result<LabelReport, StageError> {
    crate::io::refuse_inputs(out, &[scene])?;
    let s = load_scene(scene)?;
    let start = Instant::now();
    let data = label_scene(&s, gripper, config, seed, Some(out), control)?;
    Ok(LabelReport::new(&data, config, out, start.elapsed().as_secs_f64()))
}

/// The grasp world a worker process built last, reused while its tasks stay on one scene:
/// building one settles the scene, which costs as much as a few trials.
#[derive(Default)]
pub struct WorkerWorlds {
    last: Mutex<Option<(String, Arc<GraspWorld>)>>,
}

impl WorkerWorlds {
    /// An empty cache.
    pub const fn new() -> Self {
        WorkerWorlds { last: Mutex::new(None) }
    }

    /// Runs the trials of `candidates`, the first of which is candidate `first` of the run, in
    /// the world of (`scene`, `gripper`, `config`) named `key`; returns their reason codes
    /// (N × K bytes).
    #[allow(clippy::too_many_arguments)]
    pub fn trials(
        &self,
        key: &str,
        scene: &Path,
        gripper: &GripperModel,
        config: &LabelConfig,
        seed: u64,
        candidates: &[Candidate],
        first: usize,
    ) -> Result<Vec<u8>, StageError> {
        let cached = self.last.lock().ok().and_then(|w| w.as_ref().filter(|(k, _)| k == key).map(|(_, w)| w.clone()));
        let world = match cached {
            Some(w) => w,
            None => {
                let s = load_scene(scene)?;
                config.validate()?;
                let w = Arc::new(GraspWorld::new(&s, gripper, &config.trial)?);
                if let Ok(mut slot) = self.last.lock() {
                    *slot = Some((key.to_string(), w.clone()));
                }
                w
            }
        };
        Ok(label_candidates(&world, candidates, first, &config.labels, seed)?)
    }
}
