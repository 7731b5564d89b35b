//! Sampling and settling one 10-object scene, with the object models already built.

use criterion::{Criterion, criterion_group, criterion_main};
use r2s2r_env::objects::ModelCache;
use r2s2r_env::prelude::*;
use r2s2r_env::scene::{SceneParams, sample_scene, scene_seed};

fn scene_10(c: &mut Criterion) {
    let set = ObjectSet::generate(&ObjectSetParams::default());
    let pool: Vec<ObjectRecipe> = set.split(Split::Test).cloned().collect();
    let cache = ModelCache::new();
    pool.iter().for_each(|r| {
        cache.get(r).unwrap();
    });
    let params = SceneParams { min_objects: 10, max_objects: 10, ..Default::default() };
    let mut i = 0u64;
    let mut g = c.benchmark_group("scenes");
    g.sample_size(10);
    g.bench_function("sample_and_settle_10_objects", |b| {
        b.iter(|| {
            i += 1;
            sample_scene("bench", &pool, &cache, scene_seed(0, i), &params).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, scene_10);
criterion_main!(benches);
