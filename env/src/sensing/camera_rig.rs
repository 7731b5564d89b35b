//! Camera rigs: where the cameras of an observation stand.

use serde::{Deserialize, Serialize};

use super::{Camera, Intrinsics, SensingError};
use crate::math::{Point3, Real};

/// The most cameras a rig may have: each is a 480x640 depth image (1.2 MB) and a render of
/// about 20 ms, so 256 is 300 MB and seconds per scene, and far beyond the paper's 3 to 5.
pub const MAX_CAMERAS: usize = 256;
/// VGN's workspace edge, m: the side of its TSDF cube.
pub const VGN_WORKSPACE: Real = 0.30;

/// A set of cameras around the table, every one looking at the table centre (the world origin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CameraRig {
    /// `count` cameras on a horizontal circle, azimuth k·360°/count starting at +x.
    Ring {
        /// Number of cameras (≥ 1).
        count: usize,
        /// Horizontal distance from the table centre, m (> 0; the shared bench uses 0.6).
        radius: Real,
        /// Height above the table top, m (> 0; the shared bench uses 0.5).
        height: Real,
    },
    /// `count` cameras spread evenly on a spherical band (a golden-angle spiral in elevation).
    Hemisphere {
        /// Number of cameras (≥ 1).
        count: usize,
        /// Distance from the table centre, m (> 0).
        radius: Real,
        /// Lowest elevation above the table plane, radians (range 0 to π/2).
        min_elevation: Real,
        /// Highest elevation, radians (range `min_elevation` to π/2).
        max_elevation: Real,
    },
    /// GIGA's single fixed side view: distance 2·0.3 m, 60° from the vertical, on the −y side,
    /// aimed 5 cm above the table centre (VGN's l/3 over a floor 5 cm below the table top).
    SideView,
}

impl Default for CameraRig {
    fn default() -> Self {
        let (count, radius, height) = DEFAULT_RING;
        CameraRig::Ring { count, radius, height }
    }
}

impl CameraRig {
    /// The rig's cameras, all with `intrinsics`.
    pub fn cameras(&self, intrinsics: Intrinsics) -> Result<Vec<Camera>, SensingError> {
        intrinsics.validate()?;
        let positive = |field: &'static str, v: Real| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SensingError::parameter(field, v, "must be finite and > 0"))
            }
        };
        let nonzero = |n: usize| {
            if n == 0 {
                Err(SensingError::parameter("rig.count", n, "must be ≥ 1"))
            } else if n > MAX_CAMERAS {
                Err(SensingError::parameter("rig.count", format!("{n} (at most {MAX_CAMERAS})"), "is too many cameras"))
            } else {
                Ok(())
            }
        };
        let origin = Point3::origin();
        match *self {
            CameraRig::Ring { count, radius, height } => {
                nonzero(count)?;
                positive("rig.radius", radius)?;
                positive("rig.height", height)?;
                (0..count)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as Real / count as Real;
                        Camera::look_at(intrinsics, Point3::new(radius * a.cos(), radius * a.sin(), height), origin)
                    })
                    .collect()
            }
            CameraRig::Hemisphere { count, radius, min_elevation, max_elevation } => {
                nonzero(count)?;
                positive("rig.radius", radius)?;
                let half_pi = std::f64::consts::FRAC_PI_2;
                if !(0.0..=half_pi).contains(&min_elevation) {
                    return Err(SensingError::parameter("rig.min_elevation", min_elevation, "must be in [0, π/2]"));
                }
                if !(min_elevation..=half_pi).contains(&max_elevation) {
                    return Err(SensingError::parameter(
                        "rig.max_elevation",
                        max_elevation,
                        "must be in [min_elevation, π/2]",
                    ));
                }
                // Equal-area spacing in sin(elevation), golden-angle azimuths: no two cameras align.
                let (s0, s1) = (min_elevation.sin(), max_elevation.sin());
                let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
                (0..count)
                    .map(|k| {
                        let s = s0 + (s1 - s0) * (k as Real + 0.5) / count as Real;
                        let (el, az) = (s.asin(), golden * k as Real);
                        let p = Point3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * radius;
                        Camera::look_at(intrinsics, p, origin)
                    })
                    .collect()
            }
            CameraRig::SideView => {
                let (r, theta) = (2.0 * VGN_WORKSPACE, std::f64::consts::FRAC_PI_3);
                let target = Point3::new(0.0, 0.0, VGN_WORKSPACE / 3.0 - 0.05);
                let eye = target + nalgebra::Vector3::new(0.0, -theta.sin(), theta.cos()) * r;
                Ok(vec![Camera::look_at(intrinsics, eye, target)?])
            }
        }
    }
}

/// Elevation band of a hemisphere rig named by [`CameraRig::from_settings`], degrees above the
/// table plane.
const HEMISPHERE_ELEVATIONS_DEG: (Real, Real) = (30.0, 75.0);

/// The default rig: a ring of 6 cameras 0.6 m from the table centre, 0.5 m above it (the shared
/// sensing bench's rig).
const DEFAULT_RING: (usize, Real, Real) = (6, 0.6, 0.5);

impl CameraRig {
    /// The names [`std::str::FromStr`] and [`Self::from_settings`] accept.
    pub const NAMES: [&'static str; 3] = ["ring", "hemisphere", "side"];

    /// A rig by name from the command line's settings: `count` cameras at horizontal distance
    /// `radius` and height `height` (a hemisphere puts them at the same distance from the table
    /// centre, `hypot(radius, height)`, over its elevation band); `side` ignores them.
    pub fn from_settings(kind: &str, count: usize, radius: Real, height: Real) -> Result<CameraRig, SensingError> {
        match kind {
            "ring" => Ok(CameraRig::Ring { count, radius, height }),
            "hemisphere" => Ok(CameraRig::Hemisphere {
                count,
                radius: radius.hypot(height),
                min_elevation: HEMISPHERE_ELEVATIONS_DEG.0.to_radians(),
                max_elevation: HEMISPHERE_ELEVATIONS_DEG.1.to_radians(),
            }),
            "side" => Ok(CameraRig::SideView),
            other => Err(SensingError::parameter("rig", format!("{other:?}"), "expected ring, hemisphere or side")),
        }
    }
}

/// A rig by name with the default ring's count, radius and height.
impl std::str::FromStr for CameraRig {
    type Err = SensingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (count, radius, height) = DEFAULT_RING;
        CameraRig::from_settings(s, count, radius, height)
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn every_rig_camera_sees_the_table_centre() {
        let rigs = [
            CameraRig::default(),
            CameraRig::Hemisphere { count: 7, radius: 0.7, min_elevation: 0.3, max_elevation: 1.5 },
            CameraRig::SideView,
        ];
        for rig in rigs {
            let cams = rig.cameras(Intrinsics::default()).unwrap();
            for (i, c) in cams.iter().enumerate() {
                let (u, v, z) = c.project(&Point3::origin()).unwrap();
                assert!(
                    z > 0.1 && (0.0..640.0).contains(&u) && (0.0..480.0).contains(&v),
                    "{rig:?} cam {i}: {u} {v} {z}"
                );
                assert!(c.position().z > 0.0, "{rig:?} cam {i} below the table");
            }
        }
    }

    #[test]
    fn bad_rig_parameters_are_named() {
        let e = CameraRig::Ring { count: 0, radius: 0.6, height: 0.5 }.cameras(Intrinsics::default()).unwrap_err();
        assert!(e.to_string().contains("rig.count = 0"), "{e}");
        let e = CameraRig::Ring { count: 2, radius: -1.0, height: 0.5 }.cameras(Intrinsics::default()).unwrap_err();
        assert!(e.to_string().contains("rig.radius = -1"), "{e}");
    }
}
