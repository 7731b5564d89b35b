//! Grasp candidates and labels: antipodal geometry, seeded repeatability, the mean-success
//! threshold, replica-versus-ground-truth differences, and resuming an interrupted run.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use r2s2r_env::grasp::{
    Candidate, CandidateParams, GraspError, LabelConfig, LabelParams, Labels, ObjectSurfaces, RunControl, SamplerKind,
    label_candidates, label_scene, sample_candidates,
};
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::objects::{CanShape, Shape};
use r2s2r_env::prelude::*;
use r2s2r_env::scene::{SceneSource, Table, load_scene};
use r2s2r_env::sim::{GraspConfig, GraspWorld};
use sha2::{Digest, Sha256};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn panda() -> GripperModel {
    let d = root().join("scenes/grippers/panda");
    GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), Some(&d)).unwrap()
}

fn can(id: &str, radius: f64, height: f64) -> Arc<ObjectModel> {
    let shape = Shape::Can(CanShape { radius, height, bevel: 0.003 });
    Arc::new(ObjectRecipe { id: id.into(), shape, density: 600.0, friction: 0.8 }.build().unwrap())
}

fn lone_can(radius: f64) -> Scene {
    let objects = vec![SceneObject { pose: Isometry3::identity(), model: can("can", radius, 0.12) }];
    Scene { id: "lone_can".into(), source: SceneSource::GroundTruth, seed: 0, table: Table::default(), objects }
}

fn digest(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// A small, quick configuration: few candidates, noise-free training inputs at low resolution.
fn small_config(candidates: usize, trials: usize) -> LabelConfig {
    let mut c =
        LabelConfig { candidates, chunk: 8, cloud_points: 2000, object_tsdf_resolution: 16, ..Default::default() };
    c.labels.trials = trials;
    c.observe.rig = r2s2r_env::sensing::CameraRig::Ring { count: 2, radius: 0.6, height: 0.5 };
    c.observe.intrinsics = r2s2r_env::sensing::Intrinsics::from_fov(160, 120, 58f64.to_radians());
    c
}

#[test]
fn antipodal_candidates_on_a_can_are_perpendicular_to_its_axis_within_the_friction_cone() {
    let scene = lone_can(0.03);
    let g = panda();
    let world = GraspWorld::new(&scene, &g, &GraspConfig::default()).unwrap();
    let surfaces = ObjectSurfaces::new(&scene).unwrap();
    let params = CandidateParams::default();
    let cands = sample_candidates(&world, &surfaces, &params, 200, 3).unwrap();
    assert!(cands.len() > 150, "only {} of 200 slots filled", cands.len());
    let sin_cone = params.friction.atan().sin();
    let mut side = 0;
    for c in &cands {
        assert_eq!(c.sampler, SamplerKind::Antipodal);
        assert!(c.width <= g.manifest.max_width + 1e-9);
        assert!(c.approach.dot(&c.baseline).abs() < 1e-9, "approach must be perpendicular to the baseline");
        // A 12 cm tall can is wider than no gripper: every pair crosses its side, so the
        // baseline is within the cone of a horizontal normal, i.e. nearly perpendicular to z.
        assert!(c.baseline.z.abs() <= sin_cone + 1e-6, "baseline {:?} leaves the friction cone", c.baseline);
        // Both contacts lie on the side wall, radius 3 cm (the bevel makes them a little less).
        for p in [c.contact, c.opposite] {
            let r = (p.x * p.x + p.y * p.y).sqrt();
            assert!((r - 0.03).abs() < 2e-3, "contact {p:?} is not on the wall (r = {r})");
        }
        // The chord between the contacts makes an angle with each inward normal within the cone.
        let mid = c.tcp();
        assert!((mid.x * mid.x + mid.y * mid.y).sqrt() <= 0.03 * sin_cone + 2e-3);
        side += 1;
    }
    assert_eq!(side, cands.len());
    // VGN-style candidates come fully open and approach along an anti-normal that is not upward.
    let vgn = CandidateParams { samplers: vec![SamplerKind::Vgn], ..params };
    let cands = sample_candidates(&world, &surfaces, &vgn, 50, 3).unwrap();
    assert!(!cands.is_empty());
    for c in cands {
        assert_eq!(c.width, g.manifest.max_width);
        assert!(c.approach.z < 0.1 + 1e-9);
    }
}

#[test]
fn labels_repeat_exactly_for_a_seed_and_change_with_it() {
    let scene = load_scene(&root().join("scenes/default/test_0000.json")).unwrap();
    let g = panda();
    let cfg = small_config(24, 3);
    let a = label_scene(&scene, &g, &cfg, 11, None, &mut |_| RunControl::Continue).unwrap();
    let b = label_scene(&scene, &g, &cfg, 11, None, &mut |_| RunControl::Continue).unwrap();
    let c = label_scene(&scene, &g, &cfg, 12, None, &mut |_| RunControl::Continue).unwrap();
    let (da, db, dc) =
        (digest(&a.to_npz_bytes().unwrap()), digest(&b.to_npz_bytes().unwrap()), digest(&c.to_npz_bytes().unwrap()));
    assert_eq!(da, db, "same seed, different label bytes");
    assert_ne!(da, dc, "another seed should draw other candidates");
    assert_eq!(a.labels.len(), a.candidates.len());
    assert!(a.labels.labels.contains(&1), "no positive among {} candidates", a.labels.len());
}

#[test]
fn the_threshold_sets_labels_from_mean_success() {
    // Synthetic: 10 trials each with 0..=10 successes.
    let params = LabelParams { trials: 10, threshold: 0.7 };
    let reasons: Vec<u8> = (0..=10).flat_map(|s| (0..10).map(move |t| if t < s { 0 } else { 4 })).collect();
    let labels = Labels::from_reasons(&params, reasons.clone());
    let expect: Vec<u8> = (0..=10).map(|s| (s >= 7) as u8).collect();
    assert_eq!(labels.labels, expect, "7 of 10 meets 0.7 exactly; 6 of 10 does not");
    assert_eq!(labels.mean_success[7], 0.7);
    for (threshold, positives) in [(0.0, 11), (0.5, 6), (0.71, 3), (1.0, 1)] {
        let l = Labels::from_reasons(&LabelParams { trials: 10, threshold }, reasons.clone());
        assert_eq!(l.labels.iter().filter(|&&x| x == 1).count(), positives, "threshold {threshold}");
    }
    // Real noisy trials: the one-trial ablation and the 0.7 rule label the same trials
    // differently, and raising the threshold only removes positives.
    let scene = load_scene(&root().join("scenes/default/test_0001.json")).unwrap();
    let g = panda();
    let world = GraspWorld::new(&scene, &g, &GraspConfig::default()).unwrap();
    let surfaces = ObjectSurfaces::new(&scene).unwrap();
    let cands = sample_candidates(&world, &surfaces, &CandidateParams::default(), 40, 5).unwrap();
    let p = LabelParams { trials: 6, threshold: 0.7 };
    let codes = label_candidates(&world, &cands, 0, &p, 5).unwrap();
    let mut last = usize::MAX;
    for threshold in [0.0, 0.3, 0.5, 0.7, 0.9, 1.0] {
        let l = Labels::from_reasons(&LabelParams { trials: 6, threshold }, codes.clone());
        let n = l.labels.iter().filter(|&&x| x == 1).count();
        assert!(n <= last, "threshold {threshold}: {n} positives, more than at a lower threshold");
        for (m, lab) in l.mean_success.iter().zip(&l.labels) {
            assert_eq!(*lab == 1, *m as f64 + 1e-6 >= threshold);
        }
        last = n;
    }
}

#[test]
fn a_replica_with_other_geometry_gets_other_labels_for_the_same_candidates() {
    let truth = lone_can(0.03);
    // The "reconstruction" of the can came out far too fat for the gripper.
    let mut replica = lone_can(0.05);
    replica.source = SceneSource::Replica { scene: truth.id.clone(), method: "test".into(), notes: Vec::new() };
    let g = panda();
    let cfg = GraspConfig::default();
    let (wt, wr) = (GraspWorld::new(&truth, &g, &cfg).unwrap(), GraspWorld::new(&replica, &g, &cfg).unwrap());
    let cands: Vec<Candidate> =
        sample_candidates(&wt, &ObjectSurfaces::new(&truth).unwrap(), &CandidateParams::default(), 16, 1).unwrap();
    assert!(cands.len() >= 12, "only {} candidates on the thin can", cands.len());
    let p = LabelParams { trials: 3, threshold: 0.7 };
    let lt = Labels::from_reasons(&p, label_candidates(&wt, &cands, 0, &p, 2).unwrap());
    let lr = Labels::from_reasons(&p, label_candidates(&wr, &cands, 0, &p, 2).unwrap());
    let pos_t = lt.labels.iter().filter(|&&l| l == 1).count();
    let pos_r = lr.labels.iter().filter(|&&l| l == 1).count();
    // The thin can is graspable (many of the 16 are positive), the fat one at these widths not at all.
    assert!(pos_t >= 4, "ground truth: only {pos_t} of {} positive", cands.len());
    assert_eq!(pos_r, 0, "the fat replica cannot be grasped at the thin can's width");
    // Where the geometry is the same, so are the labels: a replica that is an exact copy.
    let mut copy = truth.clone();
    copy.source = SceneSource::Replica { scene: truth.id.clone(), method: "gt".into(), notes: Vec::new() };
    let wc = GraspWorld::new(&copy, &g, &cfg).unwrap();
    let lc = Labels::from_reasons(&p, label_candidates(&wc, &cands, 0, &p, 2).unwrap());
    assert_eq!(lc.labels, lt.labels);
}

#[test]
fn an_interrupted_then_resumed_run_equals_an_uninterrupted_one() {
    let scene = load_scene(&root().join("scenes/default/test_0002.json")).unwrap();
    let g = panda();
    let cfg = small_config(20, 2);
    let dir = std::env::temp_dir().join(format!("r2s2r-labels-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (whole, split) = (dir.join("whole.npz"), dir.join("split.npz"));
    label_scene(&scene, &g, &cfg, 4, Some(&whole), &mut |_| RunControl::Continue).unwrap();
    let mut calls = 0;
    let stopped = label_scene(&scene, &g, &cfg, 4, Some(&split), &mut |_| {
        calls += 1;
        if calls == 1 { RunControl::Stop } else { RunControl::Continue }
    });
    let Err(err) = stopped else { panic!("a run told to stop after its first chunk finished") };
    assert!(matches!(err, GraspError::Interrupted { done: 8, .. }), "{err}");
    assert!(!split.exists(), "an interrupted run must not write its output");
    assert!(dir.join("split.npz.partial/chunk_000000.bin").exists());
    let mut resumed_from = None;
    label_scene(&scene, &g, &cfg, 4, Some(&split), &mut |p| {
        resumed_from.get_or_insert(p.done);
        RunControl::Continue
    })
    .unwrap();
    assert_eq!(resumed_from, Some(8), "the first chunk must come from disk");
    assert_eq!(digest(&std::fs::read(&whole).unwrap()), digest(&std::fs::read(&split).unwrap()));
    assert!(!dir.join("split.npz.partial").exists(), "the partial folder is removed at the end");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Skipping an approach that keeps clear of everything must not change what happens after it.
/// This holds only with contact recycling scaled to grasp size: at rapier's 5 cm the contacts
/// found on the way stayed frozen through the closing stroke, and most skipped trials came out
/// differently (success 46% with the approach simulated, 52% without).
#[test]
fn label_outcomes_do_not_depend_on_the_free_approach() {
    let scene = load_scene(&root().join("scenes/default/test_0000.json")).unwrap();
    let g = panda();
    let simulated =
        GraspWorld::new(&scene, &g, &GraspConfig { skip_free_approach: false, ..Default::default() }).unwrap();
    let skipping = GraspWorld::new(&scene, &g, &GraspConfig::default()).unwrap();
    let surfaces = ObjectSurfaces::new(&scene).unwrap();
    let cands = sample_candidates(&skipping, &surfaces, &CandidateParams::default(), 80, 5).unwrap();
    let (mut skipped, mut same) = (0, 0);
    for (i, c) in cands.iter().enumerate() {
        for k in 0..2 {
            let seed = (2 * i + k) as u64;
            let a = simulated.run(&c.grasp(), c.object, seed).unwrap();
            let b = skipping.run(&c.grasp(), c.object, seed).unwrap();
            if b.steps < a.steps {
                skipped += 1;
                same += usize::from(a.is_success == b.is_success);
            }
        }
    }
    assert!(skipped >= 20, "only {skipped} of {} trials had a free approach", 2 * cands.len());
    assert!(same * 10 >= skipped * 9, "{same} of {skipped} skipped trials kept their outcome");
}
