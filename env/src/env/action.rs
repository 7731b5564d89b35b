//! The env's normalized grasp action and its mapping onto a [`Grasp`].

use super::{EnvError, Workspace};
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion};
use crate::sim::Grasp;

/// Components of an action: TCP position (3), orientation quaternion (4, x y z w), width (1).
pub const ACTION_LEN: usize = 8;

/// Turns a normalized action into a grasp.
///
/// Rules, applied in order:
/// 1. The action must have [`ACTION_LEN`] components, all finite: NaN or ±∞ is an error that
///    names the component, never a silent fix.
/// 2. Every component is clipped to [−1, 1].
/// 3. Position `a[0..3]` maps linearly onto the workspace box: −1 is `min`, +1 is `max`.
/// 4. `a[3..7]` is a quaternion (x, y, z, w, scalar last) in the design's grasp frame (z =
///    approach, x = closing); it is normalized. Below a norm of 1e-6 it means the top-down
///    grasp: approach along world −z, closing along world x (quaternion (1, 0, 0, 0)).
/// 5. Width `a[7]` maps linearly onto [0, `max_width`].
///
/// # Example
/// ```
/// # use r2s2r_env::env::{Workspace, decode_action};
/// let ws = Workspace::default();
/// let g = decode_action(&[0.0, 0.0, -0.6, 0.0, 0.0, 0.0, 0.0, 0.5], &ws, 0.08).unwrap();
/// assert!((g.pose.translation.z - 0.05).abs() < 1e-12 && (g.width - 0.06).abs() < 1e-12);
/// assert!((g.pose * nalgebra::Vector3::z()).z < -0.999); // the zero quaternion: top-down
/// ```
pub fn decode_action(action: &[Real], workspace: &Workspace, max_width: Real) -> Result<Grasp, EnvError> {
    if action.len() != ACTION_LEN {
        return Err(EnvError::BadAction {
            index: action.len(),
            value: format!("{} components", action.len()),
            reason: "an action has 8 components: x y z, qx qy qz qw, width",
        });
    }
    if let Some((i, v)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EnvError::BadAction {
            index: i,
            value: v.to_string(),
            reason: "must be finite (NaN and ±inf are refused)",
        });
    }
    let a: Vec<Real> = action.iter().map(|v| v.clamp(-1.0, 1.0)).collect();
    let at = |i: usize| {
        let (lo, hi) = (workspace.min[i], workspace.max[i]);
        lo + 0.5 * (a[i] + 1.0) * (hi - lo)
    };
    let q = nalgebra::Quaternion::new(a[6], a[3], a[4], a[5]);
    let rotation = if q.norm() < 1e-6 { top_down() } else { UnitQuaternion::from_quaternion(q) };
    let pose = Isometry3::from_parts(Translation3::new(at(0), at(1), at(2)), rotation);
    Ok(Grasp { pose, width: 0.5 * (a[7] + 1.0) * max_width })
}

/// The action that decodes to `grasp` (up to rounding), for scripted policies. A position
/// outside the workspace or a width above `max_width` lands outside [−1, 1] and would be
/// clipped by [`decode_action`].
pub fn encode_grasp(grasp: &Grasp, workspace: &Workspace, max_width: Real) -> [Real; ACTION_LEN] {
    let p = grasp.pose.translation.vector;
    let q = grasp.pose.rotation.quaternion();
    let n = |i: usize| 2.0 * (p[i] - workspace.min[i]) / (workspace.max[i] - workspace.min[i]) - 1.0;
    [n(0), n(1), n(2), q.i, q.j, q.k, q.w, 2.0 * grasp.width / max_width - 1.0]
}

/// Approach along world −z, closing along world x: a half turn about x.
fn top_down() -> UnitQuaternion {
    UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), std::f64::consts::PI)
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn encode_inverts_decode_and_bad_components_are_named() {
        let ws = Workspace::default();
        let a = [0.2, -0.4, 0.1, 0.1, 0.7, -0.2, 0.3, -0.5];
        let g = decode_action(&a, &ws, 0.085).unwrap();
        let b = encode_grasp(&g, &ws, 0.085);
        let back = decode_action(&b, &ws, 0.085).unwrap();
        assert!((back.pose.translation.vector - g.pose.translation.vector).norm() < 1e-12, "{b:?}");
        assert!(back.pose.rotation.angle_to(&g.pose.rotation) < 1e-9 && (back.width - g.width).abs() < 1e-12);
        let e = decode_action(&[0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0, 1.0, 0.0], &ws, 0.08).unwrap_err();
        assert!(e.to_string().starts_with("action[4]: value NaN"), "{e}");
        assert!(decode_action(&[0.0; 7], &ws, 0.08).unwrap_err().to_string().contains("8 components"));
        // Out of bounds is clipped: 5 is the workspace's max corner, and the width its maximum.
        let g = decode_action(&[5.0, -5.0, 5.0, 0.0, 0.0, 0.0, 2.0, 9.0], &ws, 0.08).unwrap();
        assert_eq!([g.pose.translation.x, g.pose.translation.y, g.pose.translation.z], [0.35, -0.35, 0.45]);
        assert!((g.width - 0.08).abs() < 1e-12 && g.pose.rotation.angle() < 1e-12);
    }
}
