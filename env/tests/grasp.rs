//! Grippers from URDF and grasp trials in rapier: each shipped gripper lifts a can, a bottle and
//! a mug out of clutter; collisions, empty grasps, determinism and planner noise.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use r2s2r_env::gripper::{GripperError, GripperModel};
use r2s2r_env::mesh::TriMesh;
use r2s2r_env::objects::{CanShape, Shape};
use r2s2r_env::prelude::*;
use r2s2r_env::scene::{SceneSource, SettleParams, Table, settle_scene};
use r2s2r_env::sim::{FailureReason, Grasp, GraspConfig, simulate_grasp, simulate_grasps};

fn grippers_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers")
}

fn load(name: &str) -> GripperModel {
    let d = grippers_dir().join(name);
    let urdf = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "urdf"))
        .unwrap();
    // Robotiq's meshes are package:// URIs: resolve them against the gripper's own folder.
    GripperModel::load(&urdf, &d.join("manifest.json"), Some(&d)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

const GRIPPERS: [&str; 3] = ["panda", "xarm", "robotiq_2f85"];

fn can_model(id: &str, radius: f64, height: f64) -> Arc<ObjectModel> {
    let recipe = ObjectRecipe {
        id: id.into(),
        shape: Shape::Can(CanShape { radius, height, bevel: 0.003 }),
        density: 600.0,
        friction: 0.8,
    };
    Arc::new(recipe.build().unwrap())
}

/// Convex ring of `n` points at radius `r` and height `z`.
fn ring(r: f64, z: f64, n: usize) -> Vec<Point3> {
    (0..n)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / n as f64;
            Point3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

fn piece(points: Vec<Point3>) -> TriMesh {
    TriMesh { vertices: points, triangles: Vec::new() }
}

/// A bottle of revolution: body radius 3.2 cm up to 11 cm, shoulder, neck 1.3 cm up to 20 cm.
fn bottle_model() -> Arc<ObjectModel> {
    let profile = [(0.032, 0.0), (0.032, 0.11), (0.014, 0.15), (0.013, 0.2)];
    let parts: Vec<TriMesh> =
        profile.windows(2).map(|w| piece([ring(w[0].0, w[0].1, 24), ring(w[1].0, w[1].1, 24)].concat())).collect();
    let mass = 0.3;
    Arc::new(ObjectModel {
        id: "bottle_test".into(),
        category: Category::Bottle,
        mesh: parts[0].clone(),
        parts,
        mass,
        friction: 0.8,
    })
}

/// A mug: 4 cm outer radius, 5 mm wall, 9 cm tall, 16 wall pieces, a base and a handle.
fn mug_model() -> Arc<ObjectModel> {
    let (ro, ri, h, n) = (0.04, 0.035, 0.09, 16);
    let mut parts = vec![piece([ring(ro, 0.0, 24), ring(ro, 0.008, 24)].concat())];
    for k in 0..n {
        let (a0, a1) = (2.0 * PI * k as f64 / n as f64, 2.0 * PI * (k + 1) as f64 / n as f64);
        let mut pts = Vec::new();
        for a in [a0, a1] {
            for r in [ri, ro] {
                for z in [0.008, h] {
                    pts.push(Point3::new(r * a.cos(), r * a.sin(), z));
                }
            }
        }
        parts.push(piece(pts));
    }
    let handle = [[0.038, -0.006, 0.02], [0.07, 0.006, 0.075]];
    let mut pts = Vec::new();
    for x in [handle[0][0], handle[1][0]] {
        for y in [handle[0][1], handle[1][1]] {
            for z in [handle[0][2], handle[1][2]] {
                pts.push(Point3::new(x, y, z));
            }
        }
    }
    parts.push(piece(pts));
    Arc::new(ObjectModel {
        id: "mug_test".into(),
        category: Category::Mug,
        mesh: parts[0].clone(),
        parts,
        mass: 0.3,
        friction: 0.8,
    })
}

/// `target` in the middle, six cans on a 15 cm ring around it, with a corridor along −y for
/// side approaches; settled.
fn clutter_scene(target: Arc<ObjectModel>) -> Scene {
    let mut objects = vec![SceneObject { pose: Isometry3::translation(0.0, 0.0, 0.0), model: target }];
    for (k, deg) in [30.0f64, 90.0, 150.0, 210.0, 330.0].iter().enumerate() {
        let a = deg.to_radians();
        let model = can_model(&format!("can_n{k}"), 0.03, 0.1 + 0.01 * k as f64);
        objects.push(SceneObject { pose: Isometry3::translation(0.16 * a.cos(), 0.16 * a.sin(), 0.0), model });
    }
    let mut scene =
        Scene { id: "clutter".into(), source: SceneSource::GroundTruth, seed: 0, table: Table::default(), objects };
    settle_scene(&mut scene, &SettleParams::default()).unwrap();
    scene
}

/// Top-down: approach −z, closing along world x.
fn top_down(x: f64, y: f64, z: f64, width: f64) -> Grasp {
    Grasp { pose: Isometry3::new(Vector3::new(x, y, z), Vector3::x() * PI), width }
}

/// From the side, approaching along +y at height z, closing along world x.
fn from_side(z: f64, width: f64) -> Grasp {
    // Columns: x = closing (world x), y = z × x, z = approach (world +y).
    let r = nalgebra::Rotation3::from_basis_unchecked(&[Vector3::x(), Vector3::new(0.0, 0.0, -1.0), Vector3::y()]);
    Grasp {
        pose: Isometry3::from_parts(Vector3::new(0.0, 0.0, z).into(), UnitQuaternion::from_rotation_matrix(&r)),
        width,
    }
}

fn quiet() -> GraspConfig {
    let mut c = GraspConfig::default();
    c.planner.noise_scale = 0.0;
    c
}

#[test]
fn shipped_grippers_load_with_their_grasp_frame() {
    for name in GRIPPERS {
        let g = load(name);
        let open = g.width_for_drive(g.manifest.open_value);
        assert!((open - g.manifest.max_width).abs() < 1e-9, "{name}: open width {open}");
        let closed = g.width_for_drive(g.manifest.closed_value);
        assert!(closed.abs() < 0.004, "{name}: closed width {closed}");
        // Fingertips straddle the TCP along grasp x.
        let p = g.link_poses(g.manifest.open_value);
        let [a, b] = g.fingers.map(|f| p[f].translation.vector);
        assert!(a.x * b.x < 0.0, "{name}: fingers not on both sides of the TCP: {a:?} {b:?}");
        assert!(g.joints.len() >= 2, "{name}");
    }
}

fn lifts(name: &str, scene: &Scene, grasp: &Grasp, what: &str) {
    let g = load(name);
    let cfg = quiet();
    let out = simulate_grasp(scene, &g, grasp, 0, 1, &cfg).unwrap();
    assert!(out.is_success, "{name} {what}: {out:?}");
    // Carried up with the hand: its lowest point rose most of the 10 cm lift (the xArm's pads
    // let a mug slip 3 cm at every contact setting tried).
    assert!(out.target_height > 0.6 * cfg.lift_height, "{name} {what}: {out:?}");
}

#[test]
fn each_gripper_lifts_a_can_from_clutter() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    for name in GRIPPERS {
        lifts(name, &scene, &top_down(0.0, 0.0, 0.09, 0.06), "can");
    }
}

#[test]
fn each_gripper_lifts_a_bottle_by_its_body_from_clutter() {
    let scene = clutter_scene(bottle_model());
    for name in GRIPPERS {
        lifts(name, &scene, &from_side(0.06, 0.064), "bottle");
    }
}

#[test]
fn each_gripper_lifts_a_mug_by_its_body_from_clutter() {
    let scene = clutter_scene(mug_model());
    for name in GRIPPERS {
        // One finger inside, one outside the wall, on the side away from the handle.
        lifts(name, &scene, &top_down(-0.0375, 0.0, 0.055, 0.005), "mug");
    }
}

#[test]
fn fingers_into_the_table_fail_with_collision() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    for name in GRIPPERS {
        let out = simulate_grasp(&scene, &load(name), &top_down(0.0, 0.0, 0.0, 0.06), 0, 1, &quiet()).unwrap();
        assert_eq!(out.failure_reason, Some(FailureReason::CollisionOnApproach), "{name}: {out:?}");
    }
}

#[test]
fn allow_contact_leaves_a_tight_grasp_to_the_physics() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    // Opened to 5.8 cm over a 6 cm can, 1 cm below its top, the fingers overlap it by 1 mm.
    let tight = top_down(0.0, 0.0, 0.11, 0.058);
    let strict = GraspConfig { width_margin: 0.0, ..quiet() };
    let contact = GraspConfig { allow_contact: true, ..strict.clone() };
    for name in GRIPPERS {
        let g = load(name);
        let out = simulate_grasp(&scene, &g, &tight, 0, 1, &strict).unwrap();
        assert_eq!((out.failure_reason, out.steps), (Some(FailureReason::CollisionOnApproach), 0), "{name}: {out:?}");
        let out = simulate_grasp(&scene, &g, &tight, 0, 1, &contact).unwrap();
        assert!(out.steps > 0 && out.failure_reason != Some(FailureReason::CollisionOnApproach), "{name}: {out:?}");
        // The table still stops the approach.
        let out = simulate_grasp(&scene, &g, &top_down(0.0, 0.0, 0.0, 0.06), 0, 1, &contact).unwrap();
        assert_eq!(out.failure_reason, Some(FailureReason::CollisionOnApproach), "{name}: {out:?}");
    }
}

#[test]
fn grasp_on_empty_space_fails_with_empty() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    for name in GRIPPERS {
        let out = simulate_grasp(&scene, &load(name), &top_down(0.0, -0.25, 0.05, 0.06), 0, 1, &quiet()).unwrap();
        assert_eq!(out.failure_reason, Some(FailureReason::Empty), "{name}: {out:?}");
    }
}

#[test]
fn zero_noise_repeats_bit_for_bit_for_every_seed_and_thread_count() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    let g = load("panda");
    let grasp = top_down(0.004, 0.0, 0.1, 0.06);
    let tasks: Vec<_> = (0..4).map(|s| (grasp, 0, s)).collect();
    let a = simulate_grasps(&scene, &g, &quiet(), &tasks).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = one.install(|| simulate_grasps(&scene, &g, &quiet(), &tasks).unwrap());
    let c = simulate_grasp(&scene, &g, &grasp, 0, 99, &quiet()).unwrap();
    for (i, o) in a.iter().chain(&b).enumerate() {
        assert_eq!(serde_json::to_string(o).unwrap(), serde_json::to_string(&c).unwrap(), "task {i}");
    }
}

#[test]
fn with_noise_outcomes_vary_with_seed_but_repeat_per_seed() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    let g = load("panda");
    let mut cfg = GraspConfig::default();
    cfg.planner.noise_scale = 4.0;
    // Marginal: the can sits near one finger's edge, so a few mm decide.
    let grasp = top_down(0.0, 0.022, 0.1, 0.06);
    let tasks: Vec<_> = (0..24).map(|s| (grasp, 0, s)).collect();
    let a = simulate_grasps(&scene, &g, &cfg, &tasks).unwrap();
    let b = simulate_grasps(&scene, &g, &cfg, &tasks).unwrap();
    assert_eq!(a, b, "same seeds, different outcomes");
    let poses: std::collections::HashSet<String> = a.iter().map(|o| format!("{:?}", o.executed_pose)).collect();
    assert_eq!(poses.len(), tasks.len(), "each seed should reach a different pose");
    let ok = a.iter().filter(|o| o.is_success).count();
    assert!(
        0 < ok && ok < a.len(),
        "expected mixed outcomes, got {ok}/{}: {:?}",
        a.len(),
        a.iter().map(|o| o.failure_reason).collect::<Vec<_>>()
    );
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn mimic_linkage_and_package_uris_load_from_a_user_root_and_grasp() {
    // The Robotiq URDF (mimic joints, four-bar fingers, package:// STL meshes) copied away from
    // its folder: the meshes resolve only through the package root given.
    let tmp = tempfile::tempdir().unwrap();
    let src = grippers_dir().join("robotiq_2f85");
    let urdf =
        write(tmp.path(), "elsewhere/robotiq.urdf", &std::fs::read_to_string(src.join("robotiq_2f85.urdf")).unwrap());
    let manifest = src.join("manifest.json");
    let err = GripperModel::load(&urdf, &manifest, None).unwrap_err();
    assert!(matches!(err, GripperError::Mesh { .. }) && err.to_string().contains("package"), "{err}");
    let g = GripperModel::load(&urdf, &manifest, Some(&src)).unwrap();
    assert!(g.joints.iter().filter(|j| j.coupling != (1.0, 0.0)).count() == 0, "all mimics are 1:1 here");
    assert_eq!(g.joints.len(), 6);
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    // The same 3 cm deep grasp as the lift tests: 2 cm leaves the short pads on the can's bevel.
    let out = simulate_grasp(&scene, &g, &top_down(0.0, 0.0, 0.09, 0.06), 0, 3, &quiet()).unwrap();
    assert!(out.is_success, "{out:?}");
}

const GOOD: &str = r#"<robot name="t">
  <link name="palm"><collision><geometry><box size="0.04 0.1 0.04"/></geometry></collision></link>
  <link name="lf"><collision><origin xyz="0 0.005 0.05"/><geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <link name="rf"><collision><origin xyz="0 0.005 0.05"/><geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <joint name="left" type="prismatic"><parent link="palm"/><child link="lf"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="1"/></joint>
  <joint name="right" type="prismatic"><parent link="palm"/><child link="rf"/><origin rpy="0 0 3.14159265"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="1"/><mimic joint="left"/></joint>
</robot>"#;

const MANIFEST: &str = r#"{"name": "toy", "tcp_link": "palm", "tcp_xyz": [0, 0, 0.065],
  "approach_axis": [0, 0, 1], "closing_axis": [0, 1, 0], "drive_joint": "left",
  "open_value": 0.04, "closed_value": 0.0, "max_width": 0.08, "force_limit": 40.0,
  "finger_links": ["lf", "rf"]}"#;

#[test]
fn malformed_urdfs_give_errors_naming_the_element() {
    let tmp = tempfile::tempdir().unwrap();
    let m = write(tmp.path(), "m.json", MANIFEST);
    let good = write(tmp.path(), "good.urdf", GOOD);
    GripperModel::load(&good, &m, None).unwrap();
    let cases: [(&str, String, &str); 7] = [
        (
            "no limit",
            GOOD.replacen(r#"<limit lower="0" upper="0.04" effort="40" velocity="1"/></joint>"#, "</joint>", 1),
            "joint left",
        ),
        ("bad mimic", GOOD.replace(r#"<mimic joint="left"/>"#, r#"<mimic joint="nope"/>"#), "right <mimic joint>"),
        ("unknown link", GOOD.replace(r#"<child link="rf"/>"#, r#"<child link="ghost"/>"#), "ghost"),
        (
            "floating",
            GOOD.replace(
                r#"type="prismatic"><parent link="palm"/><child link="rf"/>"#,
                r#"type="floating"><parent link="palm"/><child link="rf"/>"#,
            ),
            "joint right (floating)",
        ),
        (
            "missing mesh",
            GOOD.replace(
                r#"<box size="0.02 0.01 0.05"/>"#,
                r#"<mesh filename="package://nopkg/f.stl" scale="0.001 0.001 0.001"/>"#,
            ),
            "nopkg",
        ),
        (
            "negative box",
            GOOD.replace(r#"<box size="0.04 0.1 0.04"/>"#, r#"<box size="0.04 -0.1 0.04"/>"#),
            "link palm",
        ),
        ("not xml", "<robot name=\"t\"><link".to_string(), "parse"),
    ];
    for (what, text, needle) in cases {
        let p = write(tmp.path(), &format!("{}.urdf", what.replace(' ', "_")), &text);
        let err = GripperModel::load(&p, &m, None).expect_err(what).to_string();
        assert!(err.contains(needle) && err.contains(p.file_name().unwrap().to_str().unwrap()), "{what}: {err}");
    }
    let bad_manifest = write(tmp.path(), "bad.json", &MANIFEST.replace("\"max_width\": 0.08", "\"max_width\": 5"));
    let err = GripperModel::load(&good, &bad_manifest, None).unwrap_err().to_string();
    assert!(err.contains("max_width") && err.contains('5'), "{err}");
}

#[test]
fn bad_config_and_target_are_errors_not_panics() {
    let scene = clutter_scene(can_model("can_t", 0.03, 0.12));
    let g = load("panda");
    let cfg = GraspConfig { lift_height: -1.0, ..GraspConfig::default() };
    assert!(
        simulate_grasp(&scene, &g, &top_down(0.0, 0.0, 0.1, 0.06), 0, 0, &cfg)
            .unwrap_err()
            .to_string()
            .contains("lift_height")
    );
    let e = simulate_grasp(&scene, &g, &top_down(0.0, 0.0, 0.1, 0.06), 99, 0, &quiet()).unwrap_err().to_string();
    assert!(e.contains("target"), "{e}");
}
