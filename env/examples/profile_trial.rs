use std::path::Path;
use std::time::Instant;

use r2s2r_env::grasp::{CandidateParams, LabelParams, ObjectSurfaces, label_candidates, sample_candidates};
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::scene::load_scene;
use r2s2r_env::sim::{GraspConfig, GraspWorld};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scene = load_scene(&root.join("scenes/default/test_0000.json")).unwrap();
    let d = root.join("scenes/grippers/panda");
    let g = GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), Some(&d)).unwrap();
    let t = Instant::now();
    let world = GraspWorld::new(&scene, &g, &GraspConfig::default()).unwrap();
    println!("world {:?}", t.elapsed());
    let s = ObjectSurfaces::new(&scene).unwrap();
    let t = Instant::now();
    let c = sample_candidates(&world, &s, &CandidateParams::default(), 100, 0).unwrap();
    println!("sample 100 -> {} in {:?}", c.len(), t.elapsed());
    let mut hist = [0usize; 6];
    let mut times = vec![];
    for (i, cand) in c.iter().enumerate().take(40) {
        let t = Instant::now();
        let o = world.run(&cand.grasp(), cand.object, i as u64).unwrap();
        let dt = t.elapsed();
        times.push((
            dt.as_secs_f64() * 1e3,
            o.steps,
            r2s2r_env::grasp::reason_code(&o),
            scene.objects[cand.object].model.id.clone(),
            scene.objects[cand.object].model.parts.len(),
            scene.objects[cand.object].model.parts.iter().map(|p| p.vertices.len()).sum::<usize>(),
        ));
        hist[r2s2r_env::grasp::reason_code(&o) as usize] += 1;
    }
    for t in &times {
        println!("{:.1} ms steps {} reason {} {} parts {} verts {}", t.0, t.1, t.2, t.3, t.4, t.5);
    }
    println!("{hist:?}");
    let t = Instant::now();
    let _ = label_candidates(&world, &c, 0, &LabelParams { trials: 1, threshold: 0.7 }, 0).unwrap();
    println!("label {} x1 parallel {:?}", c.len(), t.elapsed());
}
