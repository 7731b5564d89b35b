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

/// A digest of everything the trials depend on: the scene (its id and source, the table, and
/// per object its mesh and convex pieces by content, category, mass, friction and pose), the
/// gripper's files by content and its manifest, the configuration, the seed and the sampled
/// candidates themselves. A table friction change once resumed 30 of 175 rows stale.
pub(crate) fn run_key(
    scene: &Scene,
    gripper: &GripperModel,
    config: &LabelConfig,
    seed: u64,
    candidates: &[Candidate],
) -> String {
    let mut h = Sha256::new();
    // Each variable-length part is length-prefixed, so no two inputs run together alike.
    let text = |h: &mut Sha256, t: &[u8]| {
        h.update((t.len() as u64).to_le_bytes());
        h.update(t);
    };
    text(&mut h, scene.id.as_bytes());
    text(&mut h, &serde_json::to_vec(&scene.source).expect("a scene source serializes"));
    text(&mut h, &serde_json::to_vec(&scene.table).expect("a table serializes"));
    h.update((scene.objects.len() as u64).to_le_bytes());
    for o in &scene.objects {
        text(&mut h, o.model.mesh.content_hash().as_bytes());
        h.update((o.model.parts.len() as u64).to_le_bytes());
        for p in &o.model.parts {
            text(&mut h, p.content_hash().as_bytes());
        }
        text(&mut h, o.model.category.name().as_bytes());
        h.update(o.model.mass.to_le_bytes());
        h.update(o.model.friction.to_le_bytes());
        for v in o.pose.to_homogeneous().iter() {
            h.update(v.to_le_bytes());
        }
    }
    text(&mut h, gripper.files_digest.as_bytes());
    text(&mut h, &serde_json::to_vec(&gripper.manifest).expect("a manifest serializes"));
    text(&mut h, &serde_json::to_vec(config).expect("a label config serializes"));
    h.update(seed.to_le_bytes());
    h.update((candidates.len() as u64).to_le_bytes());
    for c in candidates {
        for v in c.pose().to_homogeneous().iter().chain([c.width].iter()) {
            h.update(v.to_le_bytes());
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod test {
    use std::path::PathBuf;
    use std::sync::Arc;

    use super::*;
    use crate::math::Isometry3;
    use crate::objects::Category;

    fn key(scene: &Scene, gripper: &GripperModel, config: &LabelConfig, seed: u64) -> String {
        run_key(scene, gripper, config, seed, &[])
    }

    fn panda(edit: Option<(&str, &str, &str)>) -> GripperModel {
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers/panda");
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir(tmp.path().join("meshes")).unwrap();
        for f in ["panda_hand.urdf", "manifest.json", "meshes/finger.obj"] {
            let mut bytes = std::fs::read(src.join(f)).unwrap();
            if let Some((file, from, to)) = edit
                && file == f
            {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.contains(from), "{f} holds {from:?}");
                bytes = text.replacen(from, to, 1).into_bytes();
            }
            std::fs::write(tmp.path().join(f), bytes).unwrap();
        }
        GripperModel::load(&tmp.path().join("panda_hand.urdf"), &tmp.path().join("manifest.json"), None).unwrap()
    }

    #[test]
    fn regress_resume_key_covers_every_input() {
        let scene = crate::scene::test_scene(&[Isometry3::translation(0.0, 0.0, 0.0)]);
        let (gripper, config) = (panda(None), LabelConfig::default());
        let base = key(&scene, &gripper, &config, 7);
        assert_eq!(base, key(&scene, &panda(None), &config, 7), "the same inputs give the same key");
        let mut changed: Vec<(&str, Scene)> = Vec::new();
        let mut edit = |what, f: &dyn Fn(&mut Scene, &mut crate::objects::ObjectModel)| {
            let mut s = scene.clone();
            let mut m = (*s.objects[0].model).clone();
            f(&mut s, &mut m);
            s.objects[0].model = Arc::new(m);
            changed.push((what, s));
        };
        edit("table friction", &|s, _| s.table.friction = 0.5);
        edit("table size", &|s, _| s.table.half_extents[0] = 0.6);
        edit("mesh", &|_, m| m.mesh.vertices[0].x += 1e-4);
        edit("parts", &|_, m| m.parts[0].vertices[0].x += 1e-4);
        edit("mass", &|_, m| m.mass = 0.2);
        edit("friction", &|_, m| m.friction = 0.4);
        edit("category", &|_, m| m.category = Category::Bowl);
        edit("pose", &|s, _| s.objects[0].pose = Isometry3::translation(0.01, 0.0, 0.0));
        edit("scene id", &|s, _| s.id = "other".into());
        for (what, s) in &changed {
            assert_ne!(base, key(s, &gripper, &config, 7), "{what}");
        }
        for (file, from, to) in [
            ("panda_hand.urdf", "effort=\"70\"", "effort=\"60\""),
            ("manifest.json", "70.0", "60.0"),
            ("meshes/finger.obj", "v ", "v  "),
        ] {
            assert_ne!(base, key(&scene, &panda(Some((file, from, to))), &config, 7), "{file}");
        }
        let mut c = config.clone();
        c.labels.trials += 1;
        assert_ne!(base, key(&scene, &gripper, &c, 7), "config");
        assert_ne!(base, key(&scene, &gripper, &config, 8), "seed");
    }
}
