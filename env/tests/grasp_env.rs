//! The env's state machine: seeded resets repeat byte for byte, the parallel batch step gives
//! the same outcomes as stepping each env alone, and call-order mistakes are named.

use std::path::{Path, PathBuf};

use r2s2r_env::env::{EnvError, EnvParams, GraspEnv, ObsMode, ResetOptions, SceneSet, TargetRule, step_many};
use r2s2r_env::gripper::GripperModel;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn env(params: EnvParams) -> GraspEnv {
    let set = SceneSet::load(&root().join("scenes/default"), "test", None).unwrap();
    let d = root().join("scenes/grippers/panda");
    let gripper = GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), Some(&d)).unwrap();
    GraspEnv::new(set, gripper, params).unwrap()
}

#[test]
fn seeded_resets_repeat_and_the_batch_step_matches_single_steps() {
    let mut params = EnvParams { target: TargetRule::Random, ..EnvParams::default() };
    params.obs.mode = ObsMode::Pointcloud;
    let mut a = env(params);
    let (o1, i1) = a.reset(9, &ResetOptions::default()).unwrap();
    let (o2, i2) = a.reset(9, &ResetOptions::default()).unwrap();
    assert_eq!((&o1, &i1), (&o2, &i2));
    assert_eq!(o1.points.len(), 3 * 4096);
    assert!(o1.target > 0 && o1.segmentation.contains(&o1.target), "target {} not in the cloud", o1.target);

    // Top-down grasps at the centre and off to the side.
    let actions = [vec![0.0, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.6], vec![0.3, -0.2, -0.6, 0.0, 0.0, 0.0, 0.0, 0.9]];
    let mut alone = Vec::new();
    for (k, act) in actions.iter().enumerate() {
        let mut e = a.sibling();
        e.reset(100 + k as u64, &ResetOptions::default()).unwrap();
        alone.push(e.step(act).unwrap());
    }
    let mut batch = vec![a.sibling(), a.sibling()];
    for (k, e) in batch.iter_mut().enumerate() {
        e.reset(100 + k as u64, &ResetOptions::default()).unwrap();
    }
    let together = step_many(&mut batch, &actions).unwrap();
    assert_eq!(alone, together);
    assert!(together.iter().all(|r| r.terminated && !r.truncated));
    // One finished env refuses the batch step, and the other env is left untouched.
    batch[0].reset(7, &ResetOptions::default()).unwrap();
    assert!(matches!(step_many(&mut batch, &actions).unwrap_err(), EnvError::Order(_)));
    assert!(batch[0].step(&actions[0]).is_ok());
}

#[test]
fn call_order_and_options_are_checked() {
    let mut e = env(EnvParams::default());
    let err = e.step(&[0.0; 8]).unwrap_err();
    assert!(matches!(err, EnvError::Order(_)), "{err}");
    let err = e.reset(0, &ResetOptions { scene_index: Some(99), ..Default::default() }).unwrap_err();
    assert!(err.to_string().contains("scene_index: value 99"), "{err}");
    let (_, info) = e.reset(0, &ResetOptions { scene_id: Some("test_0002".into()), ..Default::default() }).unwrap();
    assert_eq!((info.scene_index, info.scene_id.as_str()), (2, "test_0002"));
    e.step(&[0.0; 8]).unwrap();
    assert!(matches!(e.step(&[0.0; 8]).unwrap_err(), EnvError::Order(_)));
}
