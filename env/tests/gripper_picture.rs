//! Gripper pictures: the shipped Panda and Robotiq 2F-85 drawn open and closed, front and side.

use std::path::{Path, PathBuf};

use r2s2r_env::gripper::{GripperModel, gripper_picture};
use r2s2r_env::sensing::{RgbImage, write_png};

/// Picture edge, pixels: each panel is half of it.
const SIZE: usize = 480;

fn load(name: &str) -> GripperModel {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers").join(name);
    let urdf = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "urdf"))
        .unwrap();
    // Robotiq's meshes are package:// URIs: resolve them against the gripper's own folder.
    GripperModel::load(&urdf, &d.join("manifest.json"), Some(&d)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The pixels of the panel in column `col`, row `row` of the 2×2 grid.
fn panel(img: &RgbImage, col: usize, row: usize) -> Vec<u8> {
    let (x0, x1) = (col * img.width / 2, (col + 1) * img.width / 2);
    let (y0, y1) = (row * img.height / 2, (row + 1) * img.height / 2);
    (y0..y1).flat_map(|y| img.data[(y * img.width + x0) * 3..(y * img.width + x1) * 3].to_vec()).collect()
}

fn is_red(p: &[u8]) -> bool {
    p[0] > 200 && p[1] < 40 && p[2] < 40
}

#[test]
fn shipped_grippers_draw_open_and_closed_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let shared = PathBuf::from("/tmp/gripper_pics");
    std::fs::create_dir_all(&shared).unwrap();
    for (name, file) in [("panda", "panda.png"), ("robotiq_2f85", "robotiq.png")] {
        let g = load(name);
        let img = gripper_picture(&g, SIZE, SIZE);
        assert_eq!((img.width, img.height, img.data.len()), (SIZE, SIZE, SIZE * SIZE * 3), "{name}");
        // The front view looks across the closing axis, so the fingers move in it; the side
        // view looks along it, and a parallel gripper may look the same there open and closed.
        assert!(panel(&img, 0, 0) != panel(&img, 0, 1), "{name}: open and closed look alike from the front");
        assert!(img == gripper_picture(&g, SIZE, SIZE), "{name}: not deterministic");
        // The TCP disc alone covers some 40 pixels in each of the four panels.
        let red = img.data.chunks(3).filter(|p| is_red(p)).count();
        assert!(red >= 4 * 20, "{name}: only {red} red pixels");
        let bytes = img.to_png().unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        write_png(&dir.path().join(file), &img).unwrap();
        write_png(&shared.join(file), &img).unwrap();
    }
}

#[test]
fn tiny_and_odd_sizes_do_not_panic() {
    let g = load("panda");
    for (w, h) in [(0, 0), (1, 1), (3, 2), (5, 7), (101, 63)] {
        let img = gripper_picture(&g, w, h);
        assert_eq!(img.data.len(), w * h * 3);
    }
}
