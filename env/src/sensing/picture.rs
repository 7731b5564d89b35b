//! Pictures a person can check at a glance: a scene from an oblique camera and from above,
//! side by side, each object in its instance colour.

use std::ops::RangeInclusive;

use super::{Camera, Intrinsics, Renderer, RgbImage, SensingError};
use crate::math::{Isometry3, Point3, Real};
use crate::scene::Scene;

/// Size of each of a picture's two views, pixels (width, height): large enough to tell a mug's
/// handle from a can at the shipped scenes' scale.
pub const PICTURE_SIZE: (usize, usize) = (480, 360);

/// Size of each view when a scene and its replica are stacked in one picture, pixels.
pub const REPLICA_PICTURE_SIZE: (usize, usize) = (360, 270);

/// Length of a drawn grasp's fingers along the approach, m (VGN's finger depth).
pub const PICTURE_FINGER_DEPTH: Real = 0.05;

/// The smallest and largest edge of a picture's view, pixels.
pub const PICTURE_EDGE_RANGE: RangeInclusive<usize> = 16..=4096;

/// Renders `scene` twice, from the front at 45° elevation and from straight above, into one
/// image of `2·width × height` pixels.
pub fn scene_picture(scene: &Scene, width: usize, height: usize) -> Result<RgbImage, SensingError> {
    Ok(picture_views(scene, width, height)?.0)
}

/// `scene` above `replica`, each as [`scene_picture`] draws it, in one image of
/// `2·width × 2·height` pixels.
pub fn replica_picture(scene: &Scene, replica: &Scene, width: usize, height: usize) -> Result<RgbImage, SensingError> {
    let a = scene_picture(scene, width, height)?;
    let b = scene_picture(replica, width, height)?;
    let mut data = a.data;
    data.extend_from_slice(&b.data);
    Ok(RgbImage { width: a.width, height: a.height + b.height, data })
}

/// A grasp drawn over a picture: its frame (origin at the TCP, z approach, x closing), its
/// opening and the colour of its lines.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspMark {
    /// The grasp frame in the world.
    pub pose: Isometry3,
    /// Opening, m.
    pub width: Real,
    /// Line colour.
    pub colour: [u8; 3],
}

/// [`scene_picture`] with each grasp drawn as a gripper outline: the two fingers of
/// `finger_depth` at the grasp's opening, the palm that joins them and a stem behind it.
/// Outlines are drawn over the scene, not hidden by it, so that grasps inside clutter show.
pub fn grasp_picture(
    scene: &Scene,
    marks: &[GraspMark],
    finger_depth: Real,
    width: usize,
    height: usize,
) -> Result<RgbImage, SensingError> {
    let (mut image, cameras) = picture_views(scene, width, height)?;
    for mark in marks {
        let h = 0.5 * mark.width;
        let d = finger_depth;
        let p = |x: Real, z: Real| mark.pose * Point3::new(x, 0.0, z);
        let segments =
            [(p(-h, 0.0), p(-h, -d)), (p(h, 0.0), p(h, -d)), (p(-h, -d), p(h, -d)), (p(0.0, -d), p(0.0, -d - 0.04))];
        for (k, camera) in cameras.iter().enumerate() {
            for (a, b) in &segments {
                if let (Some((ua, va, _)), Some((ub, vb, _))) = (camera.project(a), camera.project(b)) {
                    draw_line(&mut image, (k * width) as Real, width as Real, (ua, va), (ub, vb), mark.colour);
                }
            }
        }
    }
    Ok(image)
}

/// Draws a two-pixel line from `a` to `b` (pixels of one view) into the view whose left edge
/// is at `x0` and which is `w` pixels wide, clipped to that view.
fn draw_line(image: &mut RgbImage, x0: Real, w: Real, a: (Real, Real), b: (Real, Real), colour: [u8; 3]) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).clamp(1, 4 * image.width);
    for s in 0..=steps {
        let t = s as Real / steps as Real;
        let (u, v) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        for (du, dv) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let (x, y) = ((u + du - 0.5).floor(), (v + dv - 0.5).floor());
            if x < 0.0 || x >= w || y < 0.0 || y >= image.height as Real {
                continue;
            }
            let i = (y as usize * image.width + (x0 + x) as usize) * 3;
            image.data[i..i + 3].copy_from_slice(&colour);
        }
    }
}

/// The two views of [`scene_picture`] side by side, and their cameras (oblique, top).
fn picture_views(scene: &Scene, width: usize, height: usize) -> Result<(RgbImage, [Camera; 2]), SensingError> {
    for (field, v) in [("picture width", width), ("picture height", height)] {
        if !PICTURE_EDGE_RANGE.contains(&v) {
            return Err(SensingError::parameter(field, v, "must be within 16-4096 pixels"));
        }
    }
    let renderer = Renderer::new(scene)?;
    // Frame the occupied part of the table, with a margin, whatever the scene's extent.
    let reach = scene
        .objects
        .iter()
        .flat_map(|o| {
            let (lo, hi) = o.model.mesh.transformed(&o.pose).aabb();
            [lo, hi]
        })
        .map(|p| p.x.abs().max(p.y.abs()))
        .fold(0.15, Real::max)
        + 0.05;
    let intrinsics = Intrinsics::from_fov(width, height, 50f64.to_radians());
    let distance = 1.3 * reach / (25f64.to_radians()).tan();
    let target = Point3::new(0.0, 0.0, 0.03);
    let (s, c) = 45f64.to_radians().sin_cos();
    let oblique = Camera::look_at(intrinsics, Point3::new(0.0, -distance * c, distance * s), target)?;
    // Straight down, with a hair of y offset so that the camera's up vector is well defined.
    let top = Camera::look_at(intrinsics, Point3::new(0.0, -1e-3, distance), Point3::new(0.0, 0.0, 0.0))?;
    let views = [renderer.render_rgb(&oblique)?, renderer.render_rgb(&top)?];
    let mut data = vec![255u8; 2 * width * height * 3];
    for (k, view) in views.iter().enumerate() {
        for v in 0..height {
            let dst = (v * 2 * width + k * width) * 3;
            data[dst..dst + width * 3].copy_from_slice(&view.data[v * width * 3..(v + 1) * width * 3]);
        }
    }
    Ok((RgbImage { width: 2 * width, height, data }, [oblique, top]))
}
