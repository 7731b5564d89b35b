//! Building the whole default object set (546 meshes and their convex parts) with rayon.

use criterion::{Criterion, criterion_group, criterion_main};
use r2s2r_env::prelude::*;

fn build_default_set(c: &mut Criterion) {
    let set = ObjectSet::generate(&ObjectSetParams::default());
    let mut group = c.benchmark_group("objects");
    group.sample_size(10);
    group.bench_function("build_all_546", |b| b.iter(|| set.build_all().expect("the default set builds")));
    group.finish();
}

criterion_group!(benches, build_default_set);
criterion_main!(benches);
