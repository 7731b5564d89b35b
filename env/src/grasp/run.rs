//! A whole labelling run on one scene: sample, label in resumable chunks, render the training
//! inputs, write the dataset.
//!
//! [`LabelRun`] splits the run so that the chunks can be computed anywhere: here with rayon
//! ([`label_scene`]), or by remote workers (Ray) that receive a chunk's candidates as bytes
//! ([`encode_candidates`]) and return its reason codes. Every trial's seed depends only on the
//! run's seed and the candidate's index, so the bytes written do not depend on who computed
//! which chunk, or in what order.

use std::path::{Path, PathBuf};

use super::resume::{PartialStore, run_key};
use super::{
    Candidate, GraspError, LabelConfig, LabelDataset, Labels, ObjectSurfaces, RunControl, SamplerKind, TrainingInputs,
    label_candidates, sample_candidates,
};
use crate::gripper::GripperModel;
use crate::math::{Point3, Vector3};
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

/// One chunk of a run: candidates `start..end`, chunk number `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkTask {
    /// The chunk's number (its file in the partial store).
    pub index: usize,
    /// First candidate.
    pub start: usize,
    /// One past the last candidate.
    pub end: usize,
}

/// A labelling run in progress: the sampled candidates, the chunks done so far, and (with an
/// output path) the partial store that makes it resumable.
pub struct LabelRun {
    scene: Scene,
    gripper: GripperModel,
    config: LabelConfig,
    seed: u64,
    out: Option<PathBuf>,
    world: GraspWorld,
    candidates: Vec<Candidate>,
    store: Option<PartialStore>,
    reasons: Vec<Option<Vec<u8>>>,
}

impl LabelRun {
    /// Samples the candidates of `scene` and opens the partial store beside `out`, loading the
    /// chunks an earlier run with the same inputs saved.
    pub fn plan(
        scene: &Scene,
        gripper: &GripperModel,
        config: &LabelConfig,
        seed: u64,
        out: Option<&Path>,
    ) -> Result<LabelRun, GraspError> {
        config.validate()?;
        let world = GraspWorld::new(scene, gripper, &config.trial)?;
        let surfaces = ObjectSurfaces::new(scene)?;
        let candidates = sample_candidates(&world, &surfaces, &config.sampling, config.candidates, seed)?;
        let store = match out {
            Some(path) => Some(PartialStore::open(
                path,
                run_key(scene, gripper, config, seed, &candidates),
                candidates.len(),
                config,
            )?),
            None => None,
        };
        let mut run = LabelRun {
            scene: scene.clone(),
            gripper: gripper.clone(),
            config: config.clone(),
            seed,
            out: out.map(Path::to_path_buf),
            world,
            candidates,
            store,
            reasons: Vec::new(),
        };
        let chunks = run.chunks();
        run.reasons =
            chunks.iter().map(|c| run.store.as_ref().and_then(|s| s.load(c.index, c.end - c.start))).collect();
        Ok(run)
    }

    /// The sampled candidates, in slot order.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// Every chunk of the run.
    pub fn chunks(&self) -> Vec<ChunkTask> {
        let n = self.candidates.len();
        (0..n)
            .step_by(self.config.chunk)
            .enumerate()
            .map(|(index, start)| ChunkTask { index, start, end: (start + self.config.chunk).min(n) })
            .collect()
    }

    /// The chunks not yet done.
    pub fn missing(&self) -> Vec<ChunkTask> {
        self.chunks().into_iter().filter(|c| self.reasons[c.index].is_none()).collect()
    }

    /// Progress so far.
    pub fn progress(&self) -> Progress {
        let done = self.chunks().iter().filter(|c| self.reasons[c.index].is_some()).map(|c| c.end - c.start).sum();
        Progress { done, total: self.candidates.len() }
    }

    /// Runs the trials of `chunk` here, in parallel.
    pub fn compute(&self, chunk: &ChunkTask) -> Result<Vec<u8>, GraspError> {
        label_candidates(
            &self.world,
            &self.candidates[chunk.start..chunk.end],
            chunk.start,
            &self.config.labels,
            self.seed,
        )
    }

    /// Takes the reason codes of chunk `index` (computed here or elsewhere) and saves them.
    pub fn accept(&mut self, index: usize, codes: Vec<u8>) -> Result<(), GraspError> {
        let chunk = self.chunks().get(index).copied().ok_or_else(|| {
            GraspError::parameter("chunk", index, format!("the run has {} chunks", self.reasons.len()))
        })?;
        let want = (chunk.end - chunk.start) * self.config.labels.trials;
        if codes.len() != want || codes.iter().any(|&c| c as usize >= super::REASON_NAMES.len()) {
            return Err(GraspError::parameter(
                "codes",
                format!("{} bytes", codes.len()),
                format!("chunk {index} needs {want} reason codes, each below {}", super::REASON_NAMES.len()),
            ));
        }
        if let Some(s) = &self.store {
            s.save(index, &codes)?;
        }
        self.reasons[index] = Some(codes);
        Ok(())
    }

    /// Assembles the dataset once every chunk is in, renders the training inputs, and writes
    /// it to the output atomically (removing the partial store).
    pub fn finish(self) -> Result<LabelDataset, GraspError> {
        let Progress { done, total } = self.progress();
        if done < total {
            return Err(GraspError::Interrupted { done, total });
        }
        let reasons: Vec<u8> = self.reasons.into_iter().flatten().flatten().collect();
        let dataset = LabelDataset {
            scene_id: self.scene.id.clone(),
            source: self.scene.source.clone(),
            gripper: self.gripper.manifest.name.clone(),
            config: self.config.clone(),
            seed: self.seed,
            labels: Labels::from_reasons(&self.config.labels, reasons),
            inputs: TrainingInputs::render(&self.scene, &self.config, self.seed)?,
            candidates: self.candidates,
        };
        if let (Some(path), Some(store)) = (self.out.as_deref(), self.store) {
            dataset.write_npz(path)?;
            store.finish()?;
        }
        Ok(dataset)
    }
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
    let mut run = LabelRun::plan(scene, gripper, config, seed, out)?;
    for chunk in run.chunks() {
        if run.reasons[chunk.index].is_none() {
            let codes = run.compute(&chunk)?;
            run.accept(chunk.index, codes)?;
        }
        let p = run.progress();
        if control(p) == RunControl::Stop && p.done < p.total {
            return Err(GraspError::Interrupted { done: p.done, total: p.total });
        }
    }
    run.finish()
}

/// Bytes per candidate in [`encode_candidates`]: object, sampler and 13 coordinates, as f64.
const CANDIDATE_BYTES: usize = 15 * 8;

/// Candidates as little-endian bytes, for shipping a chunk to a remote worker.
pub fn encode_candidates(candidates: &[Candidate]) -> Vec<u8> {
    let mut out = Vec::with_capacity(candidates.len() * CANDIDATE_BYTES);
    for c in candidates {
        let head = [c.object as f64, c.sampler.code() as f64];
        let coords = [c.contact.coords, c.opposite.coords, c.approach, c.baseline];
        let values = head.into_iter().chain(coords.iter().flat_map(|v| [v.x, v.y, v.z])).chain([c.width]);
        for v in values {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// The inverse of [`encode_candidates`].
pub fn decode_candidates(bytes: &[u8]) -> Result<Vec<Candidate>, GraspError> {
    if !bytes.len().is_multiple_of(CANDIDATE_BYTES) {
        return Err(GraspError::parameter(
            "candidates",
            format!("{} bytes", bytes.len()),
            format!("not a multiple of {CANDIDATE_BYTES}"),
        ));
    }
    let candidate = |b: &[u8]| {
        let v: Vec<f64> = b.chunks_exact(8).map(|w| f64::from_le_bytes(w.try_into().expect("8 bytes"))).collect();
        let sampler = match v[1] as u8 {
            0 => SamplerKind::Antipodal,
            1 => SamplerKind::Vgn,
            other => return Err(GraspError::parameter("candidates", other, "unknown sampler code")),
        };
        let p = |i: usize| Vector3::new(v[i], v[i + 1], v[i + 2]);
        Ok(Candidate {
            object: v[0] as usize,
            sampler,
            contact: Point3::from(p(2)),
            opposite: Point3::from(p(5)),
            approach: p(8),
            baseline: p(11),
            width: v[14],
        })
    };
    bytes.chunks_exact(CANDIDATE_BYTES).map(candidate).collect()
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn candidates_round_trip_through_bytes() {
        let c = Candidate::from_contacts(
            3,
            SamplerKind::Vgn,
            Point3::new(0.1, -0.2, 0.05),
            Point3::new(0.13, -0.2, 0.05),
            Vector3::new(0.0, 0.0, -1.0),
        );
        let bytes = encode_candidates(&[c, c]);
        assert_eq!(bytes.len(), 2 * CANDIDATE_BYTES);
        assert_eq!(decode_candidates(&bytes).unwrap(), vec![c, c]);
        assert!(decode_candidates(&bytes[1..]).is_err());
    }
}
