//! Per-object reconstruction geometry: MISE + isosurface with an exact occupancy field (the
//! network's own cost is measured by `r2s2r experiment reconstruction`), simplification, and
//! VHACD on the simplified mesh.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use r2s2r_env::mesh::{DecompositionParams, convex_decompose, sample_surface, simplify};
use r2s2r_env::reconstruct::{MeshOccupancy, MiseParams, reconstruct_object_mesh};
use r2s2r_env::scene::load_scene;

fn bench(c: &mut Criterion) {
    let scene = load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/default/test_0000.json")).unwrap();
    let o = &scene.objects[0];
    let world = o.model.mesh.transformed(&o.pose);
    let (cloud, _) = sample_surface(&world, 3000, 0);
    let mut occupancy = MeshOccupancy::new(&world, 1e4).unwrap();
    let params = MiseParams::default();
    let mut g = c.benchmark_group("reconstruct");
    g.sample_size(10);
    g.bench_function("mise_isosurface_128_oracle", |b| {
        b.iter(|| reconstruct_object_mesh(&cloud, &mut occupancy, &params).unwrap())
    });
    let mesh = reconstruct_object_mesh(&cloud, &mut occupancy, &params).unwrap().mesh;
    eprintln!("reconstructed mesh: {} triangles", mesh.triangles.len());
    let faces = r2s2r_env::reconstruct::ReconstructParams::default().max_faces;
    g.bench_function("simplify_reconstructed", |b| b.iter(|| simplify(&mesh, faces)));
    let replica_mesh = simplify(&mesh, faces);
    g.bench_function("vhacd_reconstructed", |b| {
        b.iter(|| convex_decompose(&replica_mesh, &DecompositionParams::default()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
