//! What makes a labelling run resumable: finished chunks of trials saved beside the output as
//! they complete, under a key of everything the results depend on.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{Candidate, GraspError, LabelConfig};
use crate::gripper::GripperModel;
use crate::io::write_atomic;
use crate::scene::Scene;

/// What a progress callback tells a run to do next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunControl {
    /// Go on.
    Continue,
    /// Stop after the chunk just saved; a later run with the same inputs resumes there.
    Stop,
}

/// The record of a resumable run, `run.json` in the partial folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct RunRecord {
    key: String,
    candidates: usize,
    trials: usize,
    chunk: usize,
}

/// Saved chunks of a run: `{out}.partial/run.json` and one `chunk_NNNNNN.bin` (the chunk's
/// reason codes, N × K bytes) per finished chunk.
pub(crate) struct PartialStore {
    dir: PathBuf,
    record: RunRecord,
}

impl PartialStore {
    /// Opens the partial folder of output `out`; a folder left by a run with other inputs is
    /// cleared first, so stale trials are never mixed in.
    pub(crate) fn open(out: &Path, key: String, candidates: usize, config: &LabelConfig) -> Result<Self, GraspError> {
        let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let dir = out.with_file_name(format!("{name}.partial"));
        let record = RunRecord { key, candidates, trials: config.labels.trials, chunk: config.chunk };
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| GraspError::Io { path, source }
        };
        let file = dir.join("run.json");
        let same = std::fs::read(&file)
            .ok()
            .and_then(|b| serde_json::from_slice::<RunRecord>(&b).ok())
            .is_some_and(|r| r == record);
        if !same {
            if dir.exists() {
                // Only a partial folder of an earlier run (it holds run.json) is cleared: a folder
                // of the user's that happens to have this name is left alone.
                let ours = file.is_file() || dir.read_dir().is_ok_and(|mut d| d.next().is_none());
                if !dir.is_dir() || !ours {
                    return Err(GraspError::Format {
                        path: dir.clone(),
                        field: "(folder)".into(),
                        reason: "exists and is not a partial labelling run (no run.json): not replaced; move it, \
                                 or choose another --out"
                            .into(),
                    });
                }
                std::fs::remove_dir_all(&dir).map_err(io(&dir))?;
            }
            std::fs::create_dir_all(&dir).map_err(io(&dir))?;
            let json = serde_json::to_vec_pretty(&record).expect("a run record serializes");
            write_atomic(&file, &json).map_err(io(&file))?;
        }
        Ok(PartialStore { dir, record })
    }

    fn chunk_path(&self, chunk: usize) -> PathBuf {
        self.dir.join(format!("chunk_{chunk:06}.bin"))
    }

    /// The reason codes of chunk `chunk` if a complete one was saved.
    pub(crate) fn load(&self, chunk: usize, len: usize) -> Option<Vec<u8>> {
        std::fs::read(self.chunk_path(chunk)).ok().filter(|b| b.len() == len * self.record.trials)
    }

    /// Saves chunk `chunk` atomically.
    pub(crate) fn save(&self, chunk: usize, reasons: &[u8]) -> Result<(), GraspError> {
        let path = self.chunk_path(chunk);
        write_atomic(&path, reasons).map_err(|source| GraspError::Io { path, source })
    }

    /// Removes the folder once the output is written.
    pub(crate) fn finish(self) -> Result<(), GraspError> {
        std::fs::remove_dir_all(&self.dir).map_err(|source| GraspError::Io { path: self.dir.clone(), source })
    }
}

/// A digest of everything the trials depend on: the scene's geometry and poses, the gripper,
/// the configuration, the seed and the sampled candidates themselves.
pub(crate) fn run_key(
    scene: &Scene,
    gripper: &GripperModel,
    config: &LabelConfig,
    seed: u64,
    candidates: &[Candidate],
) -> String {
    let mut h = Sha256::new();
    h.update(scene.id.as_bytes());
    for o in &scene.objects {
        h.update(o.model.mesh.content_hash().as_bytes());
        h.update(o.model.mass.to_le_bytes());
        h.update(o.model.friction.to_le_bytes());
        for v in o.pose.to_homogeneous().iter() {
            h.update(v.to_le_bytes());
        }
    }
    h.update(serde_json::to_vec(&gripper.manifest).expect("a manifest serializes"));
    h.update(serde_json::to_vec(config).expect("a label config serializes"));
    h.update(seed.to_le_bytes());
    for c in candidates {
        for v in c.pose().to_homogeneous().iter().chain([c.width].iter()) {
            h.update(v.to_le_bytes());
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}
