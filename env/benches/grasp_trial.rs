//! Grasp-trial timings: one Panda trial on a can in clutter (restored world), a batch of 16 on
//! all cores, and the peers' standard can-grasp trial.

use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::objects::{CanShape, Shape};
use r2s2r_env::prelude::*;
use r2s2r_env::scene::{SceneSource, SettleParams, Table, settle_scene};
use r2s2r_env::sim::{CanGraspVariant, Grasp, GraspConfig, GraspWorld, can_grasp_trial_bench, simulate_grasps};

fn can(id: &str, radius: f64, height: f64) -> Arc<ObjectModel> {
    let r = ObjectRecipe {
        id: id.into(),
        shape: Shape::Can(CanShape { radius, height, bevel: 0.003 }),
        density: 600.0,
        friction: 0.8,
    };
    Arc::new(r.build().expect("can builds"))
}

fn scene() -> Scene {
    let mut objects = vec![SceneObject { pose: Isometry3::identity(), model: can("t", 0.03, 0.12) }];
    for k in 0..6 {
        let a = PI / 3.0 * k as f64 + 0.3;
        objects.push(SceneObject {
            pose: Isometry3::translation(0.16 * a.cos(), 0.16 * a.sin(), 0.0),
            model: can(&format!("n{k}"), 0.03, 0.1),
        });
    }
    let mut s =
        Scene { id: "bench".into(), source: SceneSource::GroundTruth, seed: 0, table: Table::default(), objects };
    settle_scene(&mut s, &SettleParams::default()).expect("settles");
    s
}

fn bench(c: &mut Criterion) {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers/panda");
    let g = GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), None).expect("panda loads");
    let s = scene();
    let cfg = GraspConfig::default();
    let grasp = Grasp { pose: Isometry3::new(Vector3::new(0.0, 0.0, 0.09), Vector3::x() * PI), width: 0.06 };
    let world = GraspWorld::new(&s, &g, &cfg).expect("world builds");
    let mut seed = 0;
    c.bench_function("panda_trial_clutter", |b| {
        b.iter(|| {
            seed += 1;
            world.run(&grasp, 0, seed).expect("trial runs")
        })
    });
    let tasks: Vec<_> = (0..16).map(|s| (grasp, 0, s)).collect();
    c.bench_function("panda_batch16_clutter", |b| {
        b.iter(|| simulate_grasps(&s, &g, &cfg, &tasks).expect("batch runs"))
    });
    c.bench_function("peer_can_grasp_clutter_x5", |b| {
        b.iter(|| can_grasp_trial_bench(CanGraspVariant::Clutter, 5, 0, "criterion"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
