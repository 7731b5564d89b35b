use rayon::prelude::*;

use super::format::save_scene;
use super::sample::{SceneParams, sample_scene, scene_seed};
use super::{Scene, SceneError};
use crate::io::OutputDir;
use crate::objects::{ModelCache, ObjectRecipe, ObjectSet, Split};

/// Samples `count` scenes named `{split}_{index:04}` from the objects of one split, in
/// parallel. Scene `i` depends only on `seed` and `i`, never on thread count or order.
pub fn generate_scenes(
    set: &ObjectSet,
    split: Split,
    count: usize,
    seed: u64,
    params: &SceneParams,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<Scene>, SceneError> {
    let pool: Vec<ObjectRecipe> = set.split(split).cloned().collect();
    let cache = ModelCache::new();
    let name = match split {
        Split::Train => "train",
        Split::Test => "test",
    };
    (0..count)
        .into_par_iter()
        .map(|i| {
            let s = sample_scene(&format!("{name}_{i:04}"), &pool, &cache, scene_seed(seed, i as u64), params);
            on_done();
            s
        })
        .collect()
}

/// Writes scenes into the folder `out` atomically: they appear all together or not at all, and
/// a folder that `out` may not replace is left as it was.
pub fn save_scene_dir(scenes: &[Scene], out: &OutputDir) -> Result<(), SceneError> {
    out.write(|tmp| scenes.iter().try_for_each(|s| save_scene(s, tmp).map(|_| ())))
}
