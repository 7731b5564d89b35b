//! Plugging in a gripper from a URDF alone: the hand found in an arm-plus-hand file, a manifest
//! derived and held against the geometry, one force rule, unknown namespaces skipped.

use std::path::{Path, PathBuf};

use r2s2r_env::gripper::{GripperModel, ManifestOverrides, Packages, derive_manifest, find_hand, gripper_files};
use r2s2r_env::prelude::*;
use r2s2r_env::stage::import_gripper;

const HAND: &str = r#"
  <link name="palm"><collision><geometry><box size="0.04 0.1 0.04"/></geometry></collision></link>
  <link name="lf"><collision><origin xyz="0 0.005 0.05"/><geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <link name="rf"><collision><origin xyz="0 0.005 0.05"/><geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <joint name="left" type="prismatic"><parent link="palm"/><child link="lf"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="1"/></joint>
  <joint name="right" type="prismatic"><parent link="palm"/><child link="rf"/><origin rpy="0 0 3.14159265"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="1"/><mimic joint="left"/></joint>"#;

/// A two-joint arm with the hand on its flange.
const ARM: &str = r#"
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="upper"><collision><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <link name="flange"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="80" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="flange"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="40" velocity="1"/></joint>
  <joint name="flange_palm" type="fixed"><parent link="flange"/><child link="palm"/><origin xyz="0 0 0.05"/></joint>"#;

const MANIFEST: &str = r#"{"name": "toy", "tcp_link": "palm", "tcp_xyz": [0, 0, 0.065],
  "approach_axis": [0, 0, 1], "closing_axis": [0, 1, 0], "drive_joint": "left",
  "open_value": 0.04, "closed_value": 0.0, "max_width": 0.08, "force_limit": 40.0,
  "finger_links": ["lf", "rf"]}"#;

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="toy" xmlns:drake="http://drake.mit.edu">{body}</robot>"#)
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

fn none() -> ManifestOverrides {
    ManifestOverrides::default()
}

#[test]
fn an_arm_plus_hand_urdf_imports_to_its_hand() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = write(tmp.path(), "arm.urdf", &robot(&format!("{ARM}{HAND}")));
    let source = r2s2r_env::gripper::UrdfSource::read(&urdf).unwrap();
    let hand = find_hand(&urdf, &source.robot, None).unwrap();
    assert_eq!((hand.root.as_str(), hand.drive.as_str()), ("palm", "left"));

    let d = derive_manifest(&urdf, None, &Packages::default(), &none()).unwrap();
    let m = &d.manifest;
    assert_eq!(m.tcp_link, "palm");
    assert_eq!(m.finger_links, ["lf".to_string(), "rf".to_string()]);
    assert!((m.max_width - 0.08).abs() < 1e-6, "{m:?}");
    assert_eq!(m.closing_axis, [0.0, 1.0, 0.0]);
    assert_eq!(m.approach_axis, [0.0, 0.0, 1.0]);
    // 1.5 cm behind the fingertips (at 0.075 m), midway between the pads.
    assert!((m.tcp_xyz[2] - 0.06).abs() < 1e-6 && m.tcp_xyz[1].abs() < 1e-9, "{:?}", m.tcp_xyz);
    assert_eq!((m.open_value, m.closed_value), (0.04, 0.0));
    assert_eq!(m.force_limit, Some(40.0), "the URDF's 40 N effort is plausible");
    for field in ["max_width", "tcp_xyz", "closing_axis", "approach_axis", "force_limit", "finger_links"] {
        assert!(m.derivation.contains_key(field), "{field} has no derivation: {:?}", m.derivation);
    }
    assert!(d.notes.iter().any(|n| n.contains("below link palm")), "{:?}", d.notes);

    let out = tmp.path().join("toy_gripper");
    let r = import_gripper(&urdf, &out, false, None, &Packages::default(), &none()).unwrap();
    let written = std::fs::read_to_string(&r.urdf).unwrap();
    assert!(!written.contains("shoulder") && !written.contains("\"base\""), "the arm was written: {written}");
    let (u, mf) = gripper_files(&out).unwrap();
    let g = GripperModel::load(&u, &mf, None).unwrap();
    assert_eq!(g.joints.len(), 2);
    // The same manifest also loads against the whole arm-plus-hand file, which is cut to the hand.
    let g2 = GripperModel::load(&urdf, &mf, None).unwrap();
    assert_eq!(g2.links.len(), 3);
    assert!(g2.notes.iter().any(|n| n.contains("hand below link palm")), "{:?}", g2.notes);
    // An --out that is somebody's folder is not replaced.
    let theirs = tmp.path().join("theirs");
    write(&theirs, "thesis.tex", "years of work");
    let e = import_gripper(&urdf, &theirs, false, None, &Packages::default(), &none()).unwrap_err().to_string();
    assert!(e.contains("did not write") && theirs.join("thesis.tex").is_file(), "{e}");
}

#[test]
fn a_manifest_inconsistent_with_its_urdf_is_refused_with_both_values() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = write(tmp.path(), "toy.urdf", &robot(HAND));
    GripperModel::load(&urdf, &write(tmp.path(), "good.json", MANIFEST), None).unwrap();
    let cases = [
        ("max_width", MANIFEST.replace("\"max_width\": 0.08", "\"max_width\": 0.12"), ["0.12", "0.0800"]),
        ("tcp_xyz", MANIFEST.replace("[0, 0, 0.065]", "[0, 0, 0.0]"), ["[0.0, 0.0, 0.0]", "0.0600"]),
        (
            "approach_axis",
            MANIFEST.replace("\"approach_axis\": [0, 0, 1]", "\"approach_axis\": [0, 0, -1]"),
            ["-1.0", "0.000, 0.000, 1.000"],
        ),
        (
            "closing_axis",
            MANIFEST.replace("\"closing_axis\": [0, 1, 0]", "\"closing_axis\": [1, 0, 0]"),
            ["[1.0, 0.0, 0.0]", "0.000, 1.000, 0.000"],
        ),
    ];
    for (field, text, values) in cases {
        let m = write(tmp.path(), &format!("{field}.json"), &text);
        let e = GripperModel::load(&urdf, &m, None).expect_err(field).to_string();
        assert!(e.contains(field) && e.contains(&format!("{field}.json")), "{field}: {e}");
        for v in values {
            assert!(e.contains(v), "{field}: {v} missing from: {e}");
        }
    }
}

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers").join(name)
}

#[test]
fn grip_force_is_honoured_on_a_revolute_drive_whatever_the_urdf_effort() {
    let src = shipped("robotiq_2f85");
    let text = std::fs::read_to_string(src.join("robotiq_2f85.urdf")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let strong = write(
        tmp.path(),
        "strong.urdf",
        &text.replace("effort=\"3.4\"", "effort=\"1000\"").replace("effort=\"8.0\"", "effort=\"50\""),
    );
    let manifest = src.join("manifest.json");
    let a = GripperModel::load(&src.join("robotiq_2f85.urdf"), &manifest, Some(&src)).unwrap();
    let b = GripperModel::load(&strong, &manifest, Some(&src)).unwrap();
    assert_eq!(a.grip_force, 60.0);
    let caps = |g: &GripperModel| g.joints.iter().map(|j| j.motor_cap).collect::<Vec<_>>();
    assert_eq!(caps(&a), caps(&b));
    // 60 N at a pad some 7 cm from the drive's axis.
    assert!((3.0..6.0).contains(&caps(&a)[a.drive]), "{:?}", caps(&a));

    let can = ObjectRecipe {
        id: "can".into(),
        shape: r2s2r_env::objects::Shape::Can(r2s2r_env::objects::CanShape {
            radius: 0.03,
            height: 0.12,
            bevel: 0.003,
        }),
        density: 600.0,
        friction: 0.8,
    };
    let mut scene = Scene {
        id: "one".into(),
        source: r2s2r_env::scene::SceneSource::GroundTruth,
        seed: 0,
        table: r2s2r_env::scene::Table::default(),
        objects: vec![SceneObject { pose: Isometry3::identity(), model: std::sync::Arc::new(can.build().unwrap()) }],
    };
    r2s2r_env::scene::settle_scene(&mut scene, &Default::default()).unwrap();
    let grasp =
        Grasp { pose: Isometry3::new(Vector3::new(0.0, 0.0, 0.09), Vector3::x() * std::f64::consts::PI), width: 0.07 };
    let cfg = GraspConfig::default();
    let (oa, ob) = (
        simulate_grasp(&scene, &a, &grasp, 0, 5, &cfg).unwrap(),
        simulate_grasp(&scene, &b, &grasp, 0, 5, &cfg).unwrap(),
    );
    assert_eq!(format!("{oa:?}"), format!("{ob:?}"));
    assert!(oa.is_success, "{oa:?}");

    // Silent manifest: the effort counts, through the drive's lever, and loading says so.
    let silent = write(
        tmp.path(),
        "silent.json",
        &std::fs::read_to_string(&manifest).unwrap().replace("\"force_limit\": 60.0,", ""),
    );
    let c = GripperModel::load(&src.join("robotiq_2f85.urdf"), &silent, Some(&src)).unwrap();
    assert!(c.notes.iter().any(|n| n.contains("URDF effort 3.4")), "{:?}", c.notes);
    assert!((c.grip_force - 3.4 / r2s2r_env::gripper::levers(&c)[c.drive]).abs() < 1e-9);
}

#[test]
fn elements_of_unknown_namespaces_are_skipped_with_a_note() {
    let tmp = tempfile::tempdir().unwrap();
    let body = HAND.replace(
        "<joint name=\"left\"",
        "<drake:collision_filter_group name=\"g\"><drake:member link=\"lf\"/></drake:collision_filter_group>\n  <joint name=\"left\"",
    ).replace("<axis xyz=\"0 1 0\"/>\n    <limit lower=\"0\" upper=\"0.04\" effort=\"40\" velocity=\"1\"/></joint>\n  <joint name=\"right\"", "<axis xyz=\"0 1 0\"/>\n    <limit lower=\"0\" upper=\"0.04\" effort=\"40\" velocity=\"1\"/><drake:gear_ratio value=\"1\"/></joint>\n  <joint name=\"right\"");
    assert!(body.contains("drake:gear_ratio") && body.contains("drake:member"));
    let urdf = write(tmp.path(), "drake.urdf", &robot(&body));
    let g = GripperModel::load(&urdf, &write(tmp.path(), "m.json", MANIFEST), None).unwrap();
    assert!(g.notes.iter().any(|n| n.contains("skipped 2 drake:")), "{:?}", g.notes);
}

#[test]
fn a_urdf_file_works_where_a_folder_does_and_two_urdfs_are_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let a = write(tmp.path(), "a.urdf", &robot(HAND));
    write(tmp.path(), "b.urdf", &robot(HAND));
    let m = write(tmp.path(), "manifest.json", MANIFEST);
    let e = gripper_files(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("a.urdf") && e.contains("b.urdf") && e.contains("exactly one"), "{e}");
    assert_eq!(gripper_files(&a).unwrap(), (a.clone(), m));
}

#[test]
fn uncoupled_sibling_fingers_are_coupled_with_a_note() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = write(tmp.path(), "nomimic.urdf", &robot(&HAND.replace("<mimic joint=\"left\"/>", "")));
    let d = derive_manifest(&urdf, None, &Packages::default(), &none()).unwrap();
    assert!(d.notes.iter().any(|n| n.contains("no <mimic>")), "{:?}", d.notes);
    assert!((d.manifest.max_width - 0.08).abs() < 1e-6);
}

#[test]
fn regress_fixed_finger_joints_are_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let fixed = HAND
        .replace("type=\"prismatic\"", "type=\"fixed\"")
        .replace("name=\"left\"", "name=\"finger_left\"")
        .replace("name=\"right\"", "name=\"finger_right\"")
        .replace("<mimic joint=\"left\"/>", "");
    let urdf = write(tmp.path(), "fixed.urdf", &robot(&fixed));
    let e = derive_manifest(&urdf, None, &Packages::default(), &none()).unwrap_err().to_string();
    assert!(e.contains("finger_left") && e.contains("declared fixed") && e.contains("fixed.urdf"), "{e}");
}
