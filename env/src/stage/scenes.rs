//! The scene stages: sample a scene set, rearrange one, and summarise a scene file.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::StageError;
use crate::io::OutputDir;
use crate::objects::{ObjectSet, ObjectSetParams, Split};
use crate::scene::{
    Scene, SceneError, SceneParams, SceneSource, Table, generate_scenes, load_scene, load_scene_dir, rearrange_scene,
    save_scene_dir, scene_seed,
};

/// One object of a [`SceneSummary`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSummary {
    /// The object model's id.
    pub object: String,
    /// Its category.
    pub category: String,
    /// Mass, kg.
    pub mass: f64,
    /// Coulomb friction.
    pub friction: f64,
    /// Position of its frame, m.
    pub position: [f64; 3],
    /// Orientation, quaternion x, y, z, w.
    pub quaternion: [f64; 4],
    /// Triangles of its surface mesh.
    pub triangles: usize,
    /// Its convex pieces.
    pub parts: usize,
}

/// What a scene holds: its id, source, seed, table and objects.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSummary {
    /// The scene's id.
    pub id: String,
    /// Ground truth, rearranged, or a replica and its method.
    pub source: SceneSource,
    /// The seed it was sampled with.
    pub seed: u64,
    /// The table.
    pub table: Table,
    /// Its objects, in instance-id order.
    pub objects: Vec<ObjectSummary>,
}

impl SceneSummary {
    /// The summary of `s`.
    pub fn of(s: &Scene) -> Self {
        let objects = s
            .objects
            .iter()
            .map(|o| {
                let t = o.pose.translation.vector;
                let q = o.pose.rotation.quaternion();
                ObjectSummary {
                    object: o.model.id.clone(),
                    category: o.category().name().to_string(),
                    mass: o.model.mass,
                    friction: o.model.friction,
                    position: [t.x, t.y, t.z],
                    quaternion: [q.i, q.j, q.k, q.w],
                    triangles: o.model.mesh.triangles.len(),
                    parts: o.model.parts.len(),
                }
            })
            .collect();
        SceneSummary { id: s.id.clone(), source: s.source.clone(), seed: s.seed, table: s.table.clone(), objects }
    }
}

/// The most scenes one `scenes generate` writes: a bound on the time and disk a mistyped count
/// can take (a scene is about 0.1 s to sample and settle and 30 kB on disk, so 10^5 scenes are
/// hours and gigabytes; the paper's largest set is 4,800).
pub const MAX_SCENE_COUNT: usize = 100_000;

/// Samples `count` scenes of `split` from the object set of `object_seed` and writes them into
/// the folder `out`, which appears whole or not at all and replaces only an earlier output of
/// this verb unless `overwrite`. `tick` is called after each scene.
#[allow(clippy::too_many_arguments)]
pub fn generate_scene_dir(
    split: Split,
    count: usize,
    seed: u64,
    object_seed: u64,
    params: &SceneParams,
    out: &Path,
    overwrite: bool,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SceneSummary>, StageError> {
    if !(1..=MAX_SCENE_COUNT).contains(&count) {
        return Err(StageError::Argument {
            field: "count",
            value: count.to_string(),
            reason: format!("must be 1 to {MAX_SCENE_COUNT}"),
        });
    }
    let out = OutputDir::new(out, "scenes generate").overwrite(overwrite);
    out.check().map_err(SceneError::from)?;
    let set = ObjectSet::generate(&ObjectSetParams { seed: object_seed, ..Default::default() });
    let scenes = generate_scenes(&set, split, count, seed, params, tick)?;
    save_scene_dir(&scenes, &out)?;
    Ok(scenes.iter().map(SceneSummary::of).collect())
}

/// Rearranges every scene of the folder `src` (same objects, new poses seeded per scene,
/// settled again) into the folder `out`, written whole or not at all; `out` may not be or hold
/// `src`, and replaces only an earlier output of this verb unless `overwrite`. `tick` is called
/// after each scene.
pub fn rearrange_scene_dir(
    src: &Path,
    seed: u64,
    out: &Path,
    overwrite: bool,
    tick: &dyn Fn(usize, usize),
) -> Result<Vec<SceneSummary>, StageError> {
    let out = OutputDir::new(out, "scenes rearrange").overwrite(overwrite).input(src);
    out.check().map_err(SceneError::from)?;
    let scenes = load_scene_dir(src)?;
    let params = SceneParams::default();
    let new: Vec<Scene> = scenes
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let r = rearrange_scene(s, scene_seed(seed, i as u64), &params);
            tick(i + 1, scenes.len());
            r
        })
        .collect::<Result<_, _>>()?;
    save_scene_dir(&new, &out)?;
    Ok(new.iter().map(SceneSummary::of).collect())
}

/// Loads and validates the scene file `path` (and its meshes) and summarises it.
pub fn describe_scene_file(path: &Path) -> Result<SceneSummary, StageError> {
    Ok(SceneSummary::of(&load_scene(path)?))
}
