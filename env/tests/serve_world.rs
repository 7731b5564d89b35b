//! A dm_env_rpc world without the network: its episode states, seeding against the env it
//! wraps, and the errors that name what was wrong.
#![cfg(feature = "serve")]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use r2s2r_env::env::{EnvSettings, GraspEnv, ResetOptions, SceneSet};
use r2s2r_env::gripper::GripperModel;
use r2s2r_env::serve::proto::tensor::{DoubleArray, Payload, StringArray, Uint64Array};
use r2s2r_env::serve::proto::{EnvironmentStateType, Tensor};
use r2s2r_env::serve::{DataAccess, EnvCache, World};
use r2s2r_env::sim::GraspConfig;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn text(s: &str) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Strings(StringArray { array: vec![s.into()] })) }
}

fn seed(v: u64) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Uint64s(Uint64Array { array: vec![v] })) }
}

fn grasp(a: [f64; 8]) -> HashMap<u64, Tensor> {
    [(1, Tensor { shape: vec![8], payload: Some(Payload::Doubles(DoubleArray { array: a.to_vec() })) })].into()
}

fn access() -> DataAccess {
    DataAccess::new(root().join("scenes/default"), root().join("scenes/grippers"), &[]).unwrap()
}

fn settings(pairs: &[(&str, Tensor)]) -> HashMap<String, Tensor> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
}

/// The uid of observation `name`.
fn uid(world: &World, name: &str) -> u64 {
    *world.specs().observations.iter().find(|(_, s)| s.name == name).unwrap().0
}

#[test]
fn a_world_follows_the_protocols_episode_states_and_the_envs_seeds() {
    let cache = EnvCache::default();
    let pointcloud = settings(&[("id", text("R2S2RGrasp")), ("obs_mode", text("pointcloud"))]);
    let mut world = World::create(&pointcloud, &access(), &cache, 64 << 20).unwrap();
    let points = uid(&world, "points");
    let state = |r: &r2s2r_env::serve::proto::StepResponse| EnvironmentStateType::try_from(r.state).unwrap();

    // The first step after a join starts an episode and ignores its actions.
    let first = world.step(&grasp([9.0; 8]), &[points]).unwrap();
    assert_eq!(state(&first), EnvironmentStateType::Running);

    // A reset with a seed observes what the env itself observes for that seed.
    world.reset(&settings(&[("seed", seed(42))])).unwrap();
    let seen = world.step(&HashMap::new(), &[points]).unwrap();
    let d = root().join("scenes/grippers/panda");
    let model = GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), Some(&d)).unwrap();
    let s = EnvSettings { obs_mode: "pointcloud".into(), ..EnvSettings::default() };
    let set = SceneSet::load(&root().join("scenes/default"), "test", None).unwrap();
    let mut env = GraspEnv::new(set, model, s.params(GraspConfig::default()).unwrap()).unwrap();
    let (obs, _) = env.reset(42, &ResetOptions::default()).unwrap();
    let Some(Payload::Floats(f)) = &seen.observations[&points].payload else { panic!("points are floats") };
    assert_eq!(f.array, obs.points, "the same seed gives the same points");

    // Mid-episode a bad action is refused by name and changes nothing; a good one ends it.
    let e = world.step(&grasp([0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.5]), &[]).unwrap_err();
    assert!(e.to_string().starts_with("grasp[2]: value NaN"), "{e}");
    assert!(world.step(&HashMap::new(), &[]).unwrap_err().to_string().contains("needs the grasp action"));
    let a = [0.0, 0.0, -0.6, 0.0, 0.0, 0.0, 0.0, 0.5];
    let done = world.step(&grasp(a), &[uid(&world, "reward")]).unwrap();
    assert_eq!(state(&done), EnvironmentStateType::Terminated);
    assert_eq!(env.step(&a).unwrap().reward, {
        let Some(Payload::Doubles(r)) = &done.observations.values().next().unwrap().payload else { panic!() };
        r.array[0]
    });
    // After the end, a step starts the next episode.
    assert_eq!(state(&world.step(&grasp(a), &[]).unwrap()), EnvironmentStateType::Running);
    let e = world.step(&grasp(a), &[999]).unwrap_err();
    assert!(e.to_string().contains("requested_observations: value 999"), "{e}");

    // A second world of the same settings shares the first one's env and sees the same.
    let mut twin = World::create(&pointcloud, &access(), &cache, 64 << 20).unwrap();
    twin.reset(&settings(&[("seed", seed(42))])).unwrap();
    assert_eq!(twin.step(&HashMap::new(), &[points]).unwrap(), seen);
}

#[test]
fn bad_world_settings_are_named() {
    let cache = EnvCache::default();
    let err = |pairs: &[(&str, Tensor)]| {
        World::create(&settings(pairs), &access(), &cache, 64 << 20).err().unwrap().to_string()
    };
    assert!(err(&[]).starts_with("id: value missing"));
    assert!(err(&[("id", text("CartPole"))]).contains("expected one of R2S2RGrasp, R2S2RClutterRemoval"));
    assert!(
        err(&[("id", text("R2S2RGrasp")), ("obs_moed", text("depth"))]).starts_with("obs_moed: value given: unknown")
    );
    assert!(err(&[("id", text("R2S2RGrasp")), ("points", text("many"))]).starts_with("points: value \"many\""));
    let e = err(&[("id", text("R2S2RGrasp")), ("scenes", text("/etc"))]);
    assert!(e.contains("outside the folders this server serves"), "{e}");
    assert!(err(&[("id", text("R2S2RGrasp")), ("gripper", text("../panda"))]).starts_with("gripper: value"));
    let huge = Tensor {
        shape: vec![2],
        payload: Some(Payload::Int64s(r2s2r_env::serve::proto::tensor::Int64Array { array: vec![32768, 32768] })),
    };
    let e = err(&[("id", text("R2S2RGrasp")), ("image_size", huge)]);
    assert!(e.contains("more than the server's message limit"), "{e}");
}
