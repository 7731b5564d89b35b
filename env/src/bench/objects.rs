use std::time::Instant;

use serde::Serialize;

use super::median;
use crate::objects::{ModelCache, ObjectSet, ObjectSetParams, Split};
use crate::scene::{SceneParams, sample_scene, scene_seed};

/// Medians of building the object set and of sampling plus settling a 10-object scene.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectsBench {
    /// Objects in the set.
    pub objects: usize,
    /// Building every object's mesh and convex pieces (rayon), s.
    pub build_all_s: f64,
    /// Sampling and settling one 10-object scene, models already built, s.
    pub scene_10_s: f64,
    /// Rayon threads used.
    pub threads: usize,
    /// Repetitions behind each median.
    pub repeats: usize,
}

/// Times the object set and scene sampling `repeats` times each.
pub fn bench_objects(repeats: usize, seed: u64) -> Result<ObjectsBench, crate::scene::SceneError> {
    let repeats = repeats.max(1);
    let set = ObjectSet::generate(&ObjectSetParams { seed, ..Default::default() });
    let mut build = Vec::new();
    for _ in 0..repeats {
        let t = Instant::now();
        set.build_all()?;
        build.push(t.elapsed().as_secs_f64());
    }
    let pool: Vec<_> = set.split(Split::Test).cloned().collect();
    let cache = ModelCache::new();
    for r in &pool {
        cache.get(r)?;
    }
    let params = SceneParams { min_objects: 10, max_objects: 10, ..Default::default() };
    let mut scene = Vec::new();
    for i in 0..repeats {
        let t = Instant::now();
        sample_scene("bench", &pool, &cache, scene_seed(seed, i as u64), &params)?;
        scene.push(t.elapsed().as_secs_f64());
    }
    Ok(ObjectsBench {
        objects: set.recipes.len(),
        build_all_s: median(build),
        scene_10_s: median(scene),
        threads: rayon::current_num_threads(),
        repeats,
    })
}
