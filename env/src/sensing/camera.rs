//! Pinhole cameras in the OpenCV convention: x right, y down, z forward.

use serde::{Deserialize, Serialize};

use super::SensingError;
use crate::math::{Isometry3, Point3, Real, Vector3};

/// Pinhole intrinsics. Pixel (u, v) is (column, row) and pixel centres sit at integer
/// coordinates: the ray of pixel (u, v) passes through ((u − cx)/fx, (v − cy)/fy, 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width, pixels (default 640, ≥ 1).
    pub width: usize,
    /// Image height, pixels (default 480, ≥ 1).
    pub height: usize,
    /// Horizontal focal length, pixels (default 580: a 57.8° horizontal field of view at 640 wide).
    pub fx: Real,
    /// Vertical focal length, pixels (default 580).
    pub fy: Real,
    /// Principal point column, pixels (default 319.5, the image centre).
    pub cx: Real,
    /// Principal point row, pixels (default 239.5).
    pub cy: Real,
}

impl Default for Intrinsics {
    fn default() -> Self {
        Intrinsics { width: 640, height: 480, fx: 580.0, fy: 580.0, cx: 319.5, cy: 239.5 }
    }
}

impl Intrinsics {
    /// VGN's and GIGA's camera: 640 × 480, fx = fy = 540, principal point (320, 240).
    pub fn vgn() -> Self {
        Intrinsics { width: 640, height: 480, fx: 540.0, fy: 540.0, cx: 320.0, cy: 240.0 }
    }

    /// Intrinsics of the given size and horizontal field of view (radians), square pixels,
    /// principal point at the image centre.
    pub fn from_fov(width: usize, height: usize, horizontal_fov: Real) -> Self {
        let fx = 0.5 * width as Real / (0.5 * horizontal_fov).tan();
        let (cx, cy) = (0.5 * (width as Real - 1.0), 0.5 * (height as Real - 1.0));
        Intrinsics { width, height, fx, fy: fx, cx, cy }
    }

    /// Horizontal field of view, radians.
    pub fn horizontal_fov(&self) -> Real {
        2.0 * (0.5 * self.width as Real / self.fx).atan()
    }

    /// Number of pixels, width × height.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// The 3 × 3 matrix K, row-major.
    pub fn matrix(&self) -> [[Real; 3]; 3] {
        [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SensingError> {
        let bad = |field, value: String, reason| Err(SensingError::Intrinsics { field, value, reason });
        // 2^15 keeps width × height × views inside the sizes the npz writer supports.
        if self.width == 0 || self.width > 1 << 15 {
            return bad("width", self.width.to_string(), "must be in 1..=32768");
        }
        if self.height == 0 || self.height > 1 << 15 {
            return bad("height", self.height.to_string(), "must be in 1..=32768");
        }
        for (field, v) in [("fx", self.fx), ("fy", self.fy)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v.to_string(), "must be finite and > 0");
            }
        }
        for (field, v) in [("cx", self.cx), ("cy", self.cy)] {
            if !v.is_finite() {
                return bad(field, v.to_string(), "must be finite");
            }
        }
        Ok(())
    }

    /// Camera-frame direction of pixel (u, v), scaled so that its z is 1 (so a ray parameter
    /// equals z-depth).
    pub fn pixel_ray(&self, u: Real, v: Real) -> Vector3 {
        Vector3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// The x of [`Self::pixel_ray`] for every column u, for loops over whole images: the same
    /// values, without a division per pixel.
    pub fn column_rays(&self) -> Vec<Real> {
        (0..self.width).map(|u| (u as Real - self.cx) / self.fx).collect()
    }

    /// Pixel coordinates (u, v) of a camera-frame point, or `None` when it is not in front (z ≤ 0).
    pub fn project(&self, p: &Point3) -> Option<(Real, Real)> {
        (p.z > 0.0).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }
}

/// A posed pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// The pinhole model.
    pub intrinsics: Intrinsics,
    /// Camera-to-world pose (OpenCV axes: x right, y down, z forward).
    pub extrinsics: Isometry3,
}

impl Camera {
    /// A camera at `eye` looking at `target`, with image "up" as close to world +z as possible
    /// (world +y when looking straight down or up).
    pub fn look_at(intrinsics: Intrinsics, eye: Point3, target: Point3) -> Result<Camera, SensingError> {
        let forward = target - eye;
        let Some(z) = forward.try_normalize(1e-12) else {
            return Err(SensingError::parameter(
                "target",
                format!("{target:?}"),
                "must differ from the camera position",
            ));
        };
        let up = if z.cross(&Vector3::z()).norm() < 1e-9 { Vector3::y() } else { Vector3::z() };
        let x = z.cross(&up).normalize();
        let y = z.cross(&x);
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
        let extrinsics = Isometry3::from_parts(eye.coords.into(), nalgebra::UnitQuaternion::from_rotation_matrix(&rot));
        Ok(Camera { intrinsics, extrinsics })
    }

    /// A camera from its 3 × 3 intrinsic matrix K and 4 × 4 camera-to-world matrix (both
    /// row-major, OpenCV axes), for an image of `width × height`. `index` names the camera in
    /// errors; the rotation block must be orthonormal with determinant 1 (within 1e-6).
    pub fn from_matrices(
        width: usize,
        height: usize,
        k: &[[Real; 3]; 3],
        pose: &[[Real; 4]; 4],
        index: usize,
    ) -> Result<Camera, SensingError> {
        let intrinsics = Intrinsics { width, height, fx: k[0][0], fy: k[1][1], cx: k[0][2], cy: k[1][2] };
        intrinsics.validate()?;
        let m = nalgebra::Matrix4::from_fn(|r, c| pose[r][c]);
        let r = m.fixed_view::<3, 3>(0, 0).into_owned();
        let ortho = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
        let rigid = m.iter().all(|v| v.is_finite())
            && ortho < 1e-6
            && (r.determinant() - 1.0).abs() < 1e-6
            && (m.fixed_view::<1, 4>(3, 0) - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).abs().max() < 1e-9;
        if !rigid {
            return Err(SensingError::Extrinsics { camera: index, value: format!("{m}") });
        }
        let rot = nalgebra::Rotation3::from_matrix(&r);
        let extrinsics = Isometry3::from_parts(
            nalgebra::Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
        );
        Ok(Camera { intrinsics, extrinsics })
    }

    /// The camera centre in the world frame.
    pub fn position(&self) -> Point3 {
        self.extrinsics.translation.vector.into()
    }

    /// The 4 × 4 camera-to-world matrix, row-major.
    pub fn extrinsic_matrix(&self) -> [[Real; 4]; 4] {
        let m = self.extrinsics.to_homogeneous();
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
    }

    /// Checks the intrinsics and that the pose is finite; `index` names the camera in errors.
    pub fn validate(&self, index: usize) -> Result<(), SensingError> {
        self.intrinsics.validate()?;
        let m = self.extrinsics.to_homogeneous();
        if m.iter().any(|v| !v.is_finite()) {
            return Err(SensingError::Extrinsics { camera: index, value: format!("{m}") });
        }
        Ok(())
    }

    /// Pixel (u, v) and z-depth of a world point, or `None` behind the camera.
    pub fn project(&self, world: &Point3) -> Option<(Real, Real, Real)> {
        let p = self.extrinsics.inverse_transform_point(world);
        self.intrinsics.project(&p).map(|(u, v)| (u, v, p.z))
    }

    /// World point seen at pixel (u, v) with z-depth `z`, m.
    pub fn back_project(&self, u: Real, v: Real, z: Real) -> Point3 {
        self.back_project_ray(self.intrinsics.pixel_ray(u, v), z)
    }

    /// World point at z-depth `z` along the camera-frame `ray` (z component 1), as
    /// [`Intrinsics::pixel_ray`] gives it.
    pub fn back_project_ray(&self, ray: Vector3, z: Real) -> Point3 {
        self.extrinsics * Point3::from(ray * z)
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn default_has_a_kinect_like_field_of_view() {
        let fov = Intrinsics::default().horizontal_fov().to_degrees();
        assert!((fov - 58.0).abs() < 1.0, "fov {fov}");
        let k = Intrinsics::from_fov(640, 480, 58f64.to_radians());
        assert!((k.horizontal_fov().to_degrees() - 58.0).abs() < 1e-9);
    }

    #[test]
    fn degenerate_intrinsics_name_the_field() {
        let k = Intrinsics { fx: 0.0, ..Default::default() };
        let msg = k.validate().unwrap_err().to_string();
        assert!(msg.contains("fx = 0"), "{msg}");
        let k = Intrinsics { width: 0, ..Default::default() };
        assert!(k.validate().unwrap_err().to_string().contains("width = 0"));
        let k = Intrinsics { cy: f64::NAN, ..Default::default() };
        assert!(k.validate().unwrap_err().to_string().contains("cy = NaN"));
    }

    #[test]
    fn look_at_uses_opencv_axes() {
        // The shared bench's cam0: ring radius 0.6 m, height 0.5 m, azimuth 0.
        let cam = Camera::look_at(Intrinsics::default(), Point3::new(0.6, 0.0, 0.5), Point3::origin()).unwrap();
        let m = cam.extrinsic_matrix();
        let expect = [
            [0.0, 0.6401843996644799, -0.7682212795973759],
            [1.0, 0.0, 0.0],
            [0.0, -0.7682212795973759, -0.6401843996644799],
        ];
        for r in 0..3 {
            for c in 0..3 {
                assert!((m[r][c] - expect[r][c]).abs() < 1e-12, "R[{r}][{c}] = {}", m[r][c]);
            }
        }
        let (u, v, z) = cam.project(&Point3::origin()).unwrap();
        assert!((u - 319.5).abs() < 1e-9 && (v - 239.5).abs() < 1e-9 && (z - 0.61f64.sqrt()).abs() < 1e-12);
        assert!(Camera::look_at(Intrinsics::default(), Point3::origin(), Point3::origin()).is_err());
        let down = Camera::look_at(Intrinsics::default(), Point3::new(0.0, 0.0, 1.0), Point3::origin()).unwrap();
        assert!(down.project(&Point3::origin()).is_some());
    }

    #[test]
    fn projection_then_back_projection_is_identity() {
        let cam =
            Camera::look_at(Intrinsics::default(), Point3::new(0.3, -0.5, 0.4), Point3::new(0.0, 0.0, 0.05)).unwrap();
        for &(u, v, z) in &[(0.0, 0.0, 0.3), (639.0, 479.0, 1.7), (123.25, 400.5, 0.75)] {
            let p = cam.back_project(u, v, z);
            let (u2, v2, z2) = cam.project(&p).unwrap();
            assert!((u - u2).abs() < 1e-9 && (v - v2).abs() < 1e-9 && (z - z2).abs() < 1e-12, "({u},{v},{z})");
        }
    }
}
