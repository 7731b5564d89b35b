//! Scene sampling, settling, files and their errors.

use std::path::Path;

use r2s2r_env::io::OutputDir;
use r2s2r_env::math::tilt_angle;
use r2s2r_env::objects::ModelCache;
use r2s2r_env::prelude::*;
use r2s2r_env::scene::*;
use rapier3d::parry::query;

fn test_pool() -> Vec<ObjectRecipe> {
    ObjectSet::generate(&ObjectSetParams::default()).split(Split::Test).cloned().collect()
}

fn dir_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn same_seed_gives_same_bytes_and_another_seed_differs() {
    let set = ObjectSet::generate(&ObjectSetParams::default());
    let params = SceneParams::default();
    let tmp = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    for (name, seed) in [("a", 7), ("b", 7), ("c", 8)] {
        let scenes = generate_scenes(&set, Split::Test, 3, seed, &params, &|| {}).unwrap();
        save_scene_dir(&scenes, &OutputDir::new(tmp.path().join(name), "test")).unwrap();
        bytes.push(dir_bytes(&tmp.path().join(name)));
    }
    assert!(!bytes[0].is_empty());
    assert!(bytes[0] == bytes[1], "same seed, different files");
    assert!(bytes[0] != bytes[2], "different seeds, same files");
}

#[test]
fn sampled_scenes_are_upright_separate_and_on_the_table() {
    let pool = test_pool();
    let cache = ModelCache::new();
    let params = SceneParams::default();
    for i in 0..6 {
        let scene = sample_scene(&format!("s{i}"), &pool, &cache, scene_seed(3, i), &params).unwrap();
        let n = scene.objects.len();
        assert!((5..=10).contains(&n), "scene {i}: {n} objects");
        let shapes: Vec<_> = scene
            .objects
            .iter()
            .map(|o| {
                let parts: Vec<_> = o
                    .model
                    .parts
                    .iter()
                    .map(|p| {
                        let pts: Vec<_> = p.vertices.iter().map(r2s2r_env::math::to_glam_point).collect();
                        (rapier3d::math::Pose::IDENTITY, rapier3d::prelude::SharedShape::convex_hull(&pts).unwrap())
                    })
                    .collect();
                rapier3d::prelude::SharedShape::compound(parts)
            })
            .collect();
        for (a, oa) in scene.objects.iter().enumerate() {
            let tilt = tilt_angle(&oa.pose.rotation).to_degrees();
            assert!(tilt < 5.0, "scene {i}: {} tilted {tilt:.2}°", oa.model.id);
            let (lo, hi) = oa.model.mesh.transformed(&oa.pose).aabb();
            assert!(lo.z > -0.002, "scene {i}: {} sank to z = {}", oa.model.id, lo.z);
            assert!(
                hi.x.abs().max(lo.x.abs()) < scene.table.half_extents[0],
                "scene {i}: {} off the table",
                oa.model.id
            );
            for (b, ob) in scene.objects.iter().enumerate().skip(a + 1) {
                let d = query::distance(
                    &r2s2r_env::math::to_glam_pose(&oa.pose),
                    shapes[a].as_ref(),
                    &r2s2r_env::math::to_glam_pose(&ob.pose),
                    shapes[b].as_ref(),
                )
                .unwrap()
                .distance;
                assert!(d > 0.0, "scene {i}: {} and {} interpenetrate (distance {d})", oa.model.id, ob.model.id);
            }
        }
    }
}

#[test]
fn save_then_load_is_lossless() {
    let pool = test_pool();
    let scene = sample_scene("s", &pool, &ModelCache::new(), 11, &SceneParams::default()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let path = save_scene(&scene, tmp.path()).unwrap();
    let back = load_scene(&path).unwrap();
    assert_eq!(back.objects.len(), scene.objects.len());
    for (a, b) in scene.objects.iter().zip(&back.objects) {
        assert_eq!(a.pose, b.pose);
        assert_eq!(a.model.parts.len(), b.model.parts.len());
        assert!((a.model.mesh.volume() - b.model.mesh.volume()).abs() < 1e-9 * a.model.mesh.volume().max(1e-9) + 1e-12);
    }
    // Saving what was loaded gives the same bytes.
    let again = tempfile::tempdir().unwrap();
    save_scene(&back, again.path()).unwrap();
    let (a, b) = (dir_bytes(tmp.path()), dir_bytes(again.path()));
    let differ: Vec<&String> = a.iter().zip(&b).filter(|(x, y)| x != y).map(|(x, _)| &x.0).collect();
    assert!(a.len() == b.len() && differ.is_empty(), "a loaded scene saves to other bytes: {differ:?}");
}

#[test]
fn rearranged_scene_keeps_objects_and_moves_them() {
    let pool = test_pool();
    let scene = sample_scene("s", &pool, &ModelCache::new(), 5, &SceneParams::default()).unwrap();
    let r = rearrange_scene(&scene, 99, &SceneParams::default()).unwrap();
    let ids = |s: &Scene| s.objects.iter().map(|o| o.model.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&scene), ids(&r));
    assert_eq!(r.source, SceneSource::Rearranged { scene: "s".into() });
    let moved = scene
        .objects
        .iter()
        .zip(&r.objects)
        .filter(|(a, b)| (a.pose.translation.vector - b.pose.translation.vector).norm() > 0.01)
        .count();
    assert!(moved >= scene.objects.len() - 1, "only {moved} objects moved");
}

#[test]
fn malformed_scene_files_name_file_field_and_value() {
    let pool = test_pool();
    let scene = sample_scene("s", &pool, &ModelCache::new(), 2, &SceneParams::default()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let path = save_scene(&scene, tmp.path()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let cases = [
        (text.replacen("\"version\": 1", "\"version\": 9", 1), "version"),
        (text.replacen("\"mass\": ", "\"mass\": -", 1), "objects[0].mass"),
        (text.replacen("\"meshes/", "\"nowhere/", 1), "objects[0].mesh"),
        (text.replacen("\"pose\"", "\"posture\"", 1), "posture"),
        ("{not json".to_string(), "(json)"),
    ];
    for (body, field) in cases {
        let bad = tmp.path().join("bad.json");
        std::fs::write(&bad, body).unwrap();
        let e = load_scene(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.json") && e.contains(field), "expected {field} in: {e}");
    }
}

#[test]
fn an_object_that_cannot_fit_is_an_error_naming_it() {
    let pool = test_pool();
    let params = SceneParams { region: [0.03, 0.03], scene_attempts: 3, ..Default::default() };
    let e = sample_scene("tiny", &pool, &ModelCache::new(), 1, &params).unwrap_err();
    assert!(matches!(e, SceneError::CannotPlace { .. }), "{e}");
    assert!(e.to_string().contains("tiny"), "{e}");
}

#[test]
fn failed_directory_write_leaves_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let r = OutputDir::new(&out, "test").write(|d| {
        std::fs::write(d.join("half.json"), b"{").unwrap();
        Err::<(), SceneError>(SceneError::BadParameter { field: "f".into(), value: "v".into(), reason: "boom".into() })
    });
    assert!(r.unwrap_err().to_string().contains("boom"));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0, "temporary directory left behind");
}

#[test]
fn a_settled_scene_must_also_come_to_rest_without_damping() {
    let pool = test_pool();
    let mut scene = sample_scene("s", &pool, &ModelCache::new(), 11, &SceneParams::default()).unwrap();
    // Sampled scenes passed the undamped check; asking it to finish within one step cannot pass,
    // since rapier sleeps a body only after it has been still for a while.
    let hurried = SettleParams { undamped_rest_time: 1.0 / 240.0, ..SettleParams::default() };
    let err = settle_scene(&mut scene.clone(), &hurried).unwrap_err();
    assert!(err.contains("does not come to rest without damping"), "{err}");
    assert!(scene.objects.iter().any(|o| err.starts_with(&o.model.id)), "{err} names no object");
    settle_scene(&mut scene, &SettleParams::default()).unwrap();
}
