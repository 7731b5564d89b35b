//! A whole labelling run on one scene: sample, label in resumable chunks, render the training
//! inputs, write the dataset.

use std::path::Path;

use super::resume::{PartialStore, run_key};
use super::{
    GraspError, LabelConfig, LabelDataset, Labels, ObjectSurfaces, RunControl, TrainingInputs, label_candidates,
    sample_candidates,
};
use crate::gripper::GripperModel;
use crate::scene::Scene;
use crate::sim::GraspWorld;

/// Where a run stands, for progress bars.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Candidates labelled so far (including those resumed from disk).
    pub done: usize,
    /// Candidates in the run.
    pub total: usize,
}

/// Labels `scene` (ground truth or replica) with `gripper`: samples `config.candidates`
/// collision-free candidates, runs `config.labels.trials` noisy trials of each, and renders the
/// training inputs. With `out`, finished chunks are saved in `{out}.partial/` as they
/// complete, a rerun with the same inputs resumes from them, and the dataset is written to
/// `out` atomically at the end. `control` is called after every chunk; returning
/// [`RunControl::Stop`] ends the run with [`GraspError::Interrupted`], keeping what was saved.
pub fn label_scene(
    scene: &Scene,
    gripper: &GripperModel,
    config: &LabelConfig,
    seed: u64,
    out: Option<&Path>,
    control: &mut dyn FnMut(Progress) -> RunControl,
) -> Result<LabelDataset, GraspError> {
    config.validate()?;
    let world = GraspWorld::new(scene, gripper, &config.trial)?;
    let surfaces = ObjectSurfaces::new(scene)?;
    let candidates = sample_candidates(&world, &surfaces, &config.sampling, config.candidates, seed)?;
    let total = candidates.len();
    let store = match out {
        Some(path) => {
            Some(PartialStore::open(path, run_key(scene, gripper, config, seed, &candidates), total, config)?)
        }
        None => None,
    };
    let k = config.labels.trials;
    let mut reasons = vec![0u8; total * k];
    let mut done = 0;
    for (chunk, start) in (0..total).step_by(config.chunk).enumerate() {
        let end = (start + config.chunk).min(total);
        let saved = store.as_ref().and_then(|s| s.load(chunk, end - start));
        let codes = match saved {
            Some(codes) => codes,
            None => {
                let codes = label_candidates(&world, &candidates[start..end], start, &config.labels, seed)?;
                if let Some(s) = &store {
                    s.save(chunk, &codes)?;
                }
                codes
            }
        };
        reasons[start * k..end * k].copy_from_slice(&codes);
        done = end;
        if control(Progress { done, total }) == RunControl::Stop && done < total {
            return Err(GraspError::Interrupted { done, total });
        }
    }
    debug_assert_eq!(done, total);
    let dataset = LabelDataset {
        scene_id: scene.id.clone(),
        source: scene.source.clone(),
        gripper: gripper.manifest.name.clone(),
        config: config.clone(),
        seed,
        labels: Labels::from_reasons(&config.labels, reasons),
        candidates,
        inputs: TrainingInputs::render(scene, config, seed)?,
    };
    if let (Some(path), Some(store)) = (out, store) {
        dataset.write_npz(path)?;
        store.finish()?;
    }
    Ok(dataset)
}
