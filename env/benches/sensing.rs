//! Sensing on the shared bench input (../shared/bench/sensing/input: ten household meshes, six
//! ring cameras, Open3D's reference depth, a 50 000-point cloud), the same units of work as its
//! Open3D and PyBullet harnesses so that medians compare directly.

use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use r2s2r_env::prelude::*;
use r2s2r_env::scene::{SceneSource, Table};
use r2s2r_env::sensing::*;

const INPUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/bench/sensing/input");

fn bench_scene() -> Scene {
    let objects = (0..10)
        .map(|i| {
            let mesh =
                r2s2r_env::mesh::read_ply(&Path::new(INPUT).join(format!("obj_{i:02}.ply"))).expect("bench mesh");
            let model = ObjectModel {
                id: format!("obj_{i:02}"),
                category: Category::Can,
                mesh,
                parts: vec![],
                mass: 0.1,
                friction: 0.8,
            };
            SceneObject { pose: Isometry3::identity(), model: Arc::new(model) }
        })
        .collect();
    let table = Table { half_extents: [0.5, 0.5], ..Default::default() };
    Scene { id: "bench".into(), source: SceneSource::GroundTruth, seed: 0, table, objects }
}

fn read_f32(name: &str) -> Vec<f32> {
    NpyArray::from_npy(&std::fs::read(Path::new(INPUT).join(name)).unwrap()).unwrap().to_f32().unwrap()
}

fn sensing(c: &mut Criterion) {
    if !Path::new(INPUT).join("depth.npy").exists() {
        eprintln!("shared bench input not found at {INPUT}; nothing to measure");
        return;
    }
    let scene = bench_scene();
    let cams = CameraRig::Ring { count: 6, radius: 0.6, height: 0.5 }.cameras(Intrinsics::default()).unwrap();
    let renderer = Renderer::new(&scene).unwrap();
    let all = rayon::current_num_threads();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();

    c.bench_function("raycast_build", |b| b.iter(|| Renderer::new(&scene).unwrap()));
    c.bench_function("depth_seg_1view_1thread", |b| b.iter(|| one.install(|| renderer.render(&cams[0]).unwrap())));
    c.bench_function(&format!("depth_seg_1view_{all}threads"), |b| b.iter(|| renderer.render(&cams[0]).unwrap()));
    c.bench_function("depth_seg_6views_1thread", |b| {
        b.iter(|| one.install(|| cams.iter().map(|k| renderer.render(k).unwrap()).collect::<Vec<_>>()))
    });
    c.bench_function(&format!("depth_seg_6views_{all}threads"), |b| {
        b.iter(|| cams.iter().map(|k| renderer.render(k).unwrap()).collect::<Vec<_>>())
    });

    let view = renderer.render(&cams[0]).unwrap();
    let kinect = NoiseModel::Kinect(KinectParams::default());
    c.bench_function("kinect_noise_1view", |b| b.iter(|| apply_noise(&view.depth, 640, 480, &kinect, 1.0, 7).unwrap()));
    let gamma = NoiseModel::Gamma(GammaParams { rate: 1.0, ..Default::default() });
    c.bench_function("gamma_noise_1view", |b| b.iter(|| apply_noise(&view.depth, 640, 480, &gamma, 1.0, 7).unwrap()));

    // The TSDF tasks integrate Open3D's reference depth, as the Open3D harness does.
    let depth = read_f32("depth.npy");
    let depths: Vec<Vec<f32>> = depth.chunks_exact(640 * 480).map(<[f32]>::to_vec).collect();
    let views: Vec<&[f32]> = depths.iter().map(Vec::as_slice).collect();
    for res in [40, 120] {
        let params = TsdfParams { resolution: res, ..Default::default() };
        let fuse = || {
            let mut t = Tsdf::new(params.clone()).unwrap();
            t.integrate_views(&views, &cams).unwrap();
            t
        };
        let t = fuse();
        eprintln!("tsdf_{res}: observed_voxels {} band_voxels {}", t.observed_voxels(), t.band_voxels());
        c.bench_function(&format!("tsdf_{res}_6views"), |b| b.iter(fuse));
    }

    let xyz = read_f32("pointcloud.npy");
    let pts: Vec<Point3> = xyz.chunks_exact(3).map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    eprintln!("pc_outlier: kept {}", remove_statistical_outliers(&pts, 20, 2.0).unwrap().len());
    c.bench_function("pc_outlier_50k", |b| b.iter(|| remove_statistical_outliers(&pts, 20, 2.0).unwrap()));
    let cloud = PointCloud::from_points(pts.clone());
    c.bench_function("pc_voxel_50k", |b| b.iter(|| cloud.voxel_down_sample(0.005).unwrap()));
    c.bench_function("pc_normals_50k", |b| b.iter(|| estimate_normals(&pts, 30, None)));

    // About 100k points: every 14th pixel of the six reference views.
    let obs = Observation {
        cameras: cams.clone(),
        depth: depths.clone(),
        masks: cams.iter().map(|k| renderer.render(k).unwrap().mask).collect(),
        scene: None,
    };
    let (fused, _) = obs.fused_cloud().unwrap();
    let big: Vec<Point3> = fused.iter().step_by(14).copied().collect();
    eprintln!("pc_outlier_100k: {} points", big.len());
    c.bench_function("pc_outlier_100k", |b| b.iter(|| remove_statistical_outliers(&big, 20, 2.0).unwrap()));
    c.bench_function("views6_to_object_clouds", |b| {
        b.iter(|| obs.object_clouds(10, &ObjectCloudParams::default()).unwrap())
    });
    let voxel3mm = ObjectCloudParams { voxel: 0.003, ..Default::default() };
    c.bench_function("views6_to_object_clouds_3mm", |b| b.iter(|| obs.object_clouds(10, &voxel3mm).unwrap()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = sensing
}
criterion_main!(benches);
