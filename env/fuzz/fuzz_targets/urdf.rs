//! Fuzzes the URDF import: text read as a URDF in each shipped gripper's folder (so its mesh
//! references resolve there), with that gripper's manifest.
#![no_main]

use std::path::{Path, PathBuf};

use r2s2r_env::gripper::{GripperManifest, GripperModel};

static GRIPPERS: std::sync::LazyLock<Vec<(PathBuf, GripperManifest)>> = std::sync::LazyLock::new(|| {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/grippers"));
    ["panda", "robotiq_2f85", "xarm"]
        .iter()
        .map(|g| (root.join(g), GripperManifest::load(&root.join(g).join("manifest.json")).expect("shipped manifest")))
        .collect()
});

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for (dir, manifest) in GRIPPERS.iter() {
        let m = dir.join("manifest.json");
        let _ = GripperModel::from_urdf_text(&dir.join("fuzz.urdf"), text, manifest.clone(), &m, None);
    }
});
