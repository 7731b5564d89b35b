//! Pictures a person can check at a glance: a scene from an oblique camera and from above,
//! side by side, each object in its instance colour.

use super::{Camera, Intrinsics, Renderer, RgbImage, SensingError};
use crate::math::{Point3, Real};
use crate::scene::Scene;

/// Renders `scene` twice, from the front at 45° elevation and from straight above, into one
/// image of `2·width × height` pixels.
pub fn scene_picture(scene: &Scene, width: usize, height: usize) -> Result<RgbImage, SensingError> {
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
    Ok(RgbImage { width: 2 * width, height, data })
}
