use std::path::Path;
use std::sync::Arc;

use super::EnvError;
use crate::scene::{Scene, SceneSource, load_scene_dir};

/// The scenes an env samples from: one split of a scene directory, and optionally the
/// replicas that stand in for them in the physics.
#[derive(Clone, Debug)]
pub struct SceneSet {
    /// Where the scenes came from, for messages.
    pub path: String,
    /// The split's name (`train`, `test`, or `all`).
    pub split: String,
    /// The scenes, in file-name order.
    pub scenes: Vec<Arc<Scene>>,
    /// Per scene, its replica: grasps run in it while the cameras still observe the scene.
    pub replicas: Option<Vec<Arc<Scene>>>,
}

impl SceneSet {
    /// Loads split `split` of `dir`: the folder `dir/split` if there is one, else the scenes of
    /// `dir` whose id starts with `{split}_` (how `r2s2r scenes generate` names them); `all`
    /// keeps every scene of `dir`. With `replica`, every scene needs a replica in that
    /// folder, found by its source scene id and holding the same number of objects.
    pub fn load(dir: &Path, split: &str, replica: Option<&Path>) -> Result<SceneSet, EnvError> {
        let sub = dir.join(split);
        let scenes = if split != "all" && sub.is_dir() {
            load_scene_dir(&sub)?
        } else {
            let all = load_scene_dir(dir)?;
            all.into_iter().filter(|s| split == "all" || s.id.starts_with(&format!("{split}_"))).collect()
        };
        let mut set = SceneSet::from_scenes(scenes, dir, split)?;
        if let Some(rdir) = replica {
            let replicas = load_scene_dir(rdir)?;
            let err = |reason: String| EnvError::SceneSet { path: rdir.display().to_string(), reason };
            let mut matched = Vec::with_capacity(set.scenes.len());
            for s in &set.scenes {
                let r = replicas
                    .iter()
                    .find(|r| matches!(&r.source, SceneSource::Replica { scene, .. } if *scene == s.id))
                    .ok_or_else(|| err(format!("no replica of scene {} (source.scene must name it)", s.id)))?;
                if r.objects.len() != s.objects.len() {
                    return Err(err(format!(
                        "replica {} has {} objects, its scene {} has {}",
                        r.id,
                        r.objects.len(),
                        s.id,
                        s.objects.len()
                    )));
                }
                matched.push(Arc::new(r.clone()));
            }
            set.replicas = Some(matched);
        }
        Ok(set)
    }

    /// A set of scenes already in memory (`dir` only names them in messages). Every scene
    /// needs at least one object.
    pub fn from_scenes(scenes: Vec<Scene>, dir: &Path, split: &str) -> Result<SceneSet, EnvError> {
        let path = dir.display().to_string();
        if scenes.is_empty() {
            return Err(EnvError::SceneSet {
                path,
                reason: format!("split {split:?} has no scenes (no {split}/ folder, no {split}_*.json)"),
            });
        }
        if let Some(s) = scenes.iter().find(|s| s.objects.is_empty()) {
            return Err(EnvError::SceneSet { path, reason: format!("scene {} has no objects to grasp", s.id) });
        }
        Ok(SceneSet { path, split: split.into(), scenes: scenes.into_iter().map(Arc::new).collect(), replicas: None })
    }

    /// Number of scenes.
    pub fn len(&self) -> usize {
        self.scenes.len()
    }

    /// Whether the set is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.scenes.is_empty()
    }

    /// The most objects in any scene: the largest instance id an observation can carry.
    pub fn max_objects(&self) -> usize {
        self.scenes.iter().map(|s| s.objects.len()).max().unwrap_or(0)
    }
}
