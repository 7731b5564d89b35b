//! What a motion planner that sees only the depth cloud can check before it moves: whether the
//! gripper, pre-shaped for a grasp, passes through observed points at the grasp pose or on the
//! straight approach to it. The paper executes Contact-GraspNet's grasps with MPlib planning
//! around the observation; this is that filter, with no access to the true geometry.

use rayon::prelude::*;

use super::grasp_trial::{back, gripper_shape, pre_shape};
use super::{Grasp, GraspConfig};
use crate::gripper::GripperModel;
use crate::math::{Isometry3, Point3, Real};

/// The box between the open fingers of a grasp, in the grasp frame (x closing, z approach).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerGap {
    /// Half the closing extent of the box, m (half the opening, plus any margin).
    pub half_width: Real,
    /// Half the box's extent across the closing axis (the finger's half thickness), m.
    pub half_thickness: Real,
    /// How far behind the TCP the box reaches (the finger depth), m.
    pub depth: Real,
    /// How far in front of the TCP it reaches, m.
    pub front: Real,
}

/// For each grasp frame (`poses`, with its own [`FingerGap`]), the smallest and largest
/// closing-axis coordinate of the points of `cloud` between its fingers, or `None` where none
/// is: where the grasped part sits along the closing axis. Parallel over grasps.
pub fn closing_extents(poses: &[Isometry3], gaps: &[FingerGap], cloud: &[Point3]) -> Vec<Option<[Real; 2]>> {
    poses
        .par_iter()
        .zip(gaps)
        .map(|(pose, gap)| {
            let inv = pose.inverse();
            cloud
                .iter()
                .map(|p| inv * p)
                .filter(|l| {
                    l.x.abs() <= gap.half_width
                        && l.y.abs() <= gap.half_thickness
                        && l.z >= -gap.depth
                        && l.z <= gap.front
                })
                .fold(None, |acc: Option<[Real; 2]>, l| match acc {
                    None => Some([l.x, l.x]),
                    Some([lo, hi]) => Some([lo.min(l.x), hi.max(l.x)]),
                })
        })
        .collect()
}

/// Observed points inside the gripper that count as a collision when none is asked for: one
/// stray depth pixel is noise, three in the gripper's volume are a surface.
pub const CLOUD_COLLISION_POINTS: usize = 3;

/// Approach poses are checked this far apart, m.
const APPROACH_STEP: Real = 0.01;

/// For each grasp, whether at least `min_points` of `cloud` lie inside the pre-shaped gripper
/// at the grasp pose or at any pose on the approach from `config.pregrasp_distance` back
/// (`min_points` above 1 tolerates sensor noise). Parallel over grasps.
pub fn cloud_collisions(
    gripper: &GripperModel,
    config: &GraspConfig,
    grasps: &[Grasp],
    cloud: &[Point3],
    min_points: usize,
) -> Vec<bool> {
    let min_points = min_points.max(1);
    let steps = (config.pregrasp_distance / APPROACH_STEP).ceil().max(0.0) as usize;
    grasps
        .par_iter()
        .map(|grasp| {
            let shape = gripper_shape(gripper, pre_shape(gripper, config, grasp));
            let (centre, radius) = shape.bounds();
            // Only points near the swept gripper can be inside it.
            let tip = grasp.pose * centre;
            let tail = back(&grasp.pose, config.pregrasp_distance) * centre;
            let near: Vec<Point3> =
                cloud.iter().filter(|p| segment_distance(p, &tip, &tail) <= radius).copied().collect();
            if near.len() < min_points {
                return false;
            }
            (0..=steps).any(|k| {
                let d = (k as Real * APPROACH_STEP).min(config.pregrasp_distance);
                shape.points_inside(&back(&grasp.pose, d), &near) >= min_points
            })
        })
        .collect()
}

fn segment_distance(p: &Point3, a: &Point3, b: &Point3) -> Real {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-12)).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

#[cfg(test)]
mod test {
    use std::path::Path;

    use super::*;
    use crate::math::{Isometry3, Translation3, UnitQuaternion, Vector3};

    fn panda() -> GripperModel {
        let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers/panda");
        GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), Some(&d)).unwrap()
    }

    #[test]
    fn only_points_inside_the_open_gripper_count() {
        let g = panda();
        let config = GraspConfig::default();
        // Top-down at 10 cm height, closing along world x, opening 4 cm (+ the margin).
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let pose = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), down);
        let grasp = Grasp { pose, width: 0.04 };
        let at = |x: Real, z: Real| vec![Point3::new(x, 0.0, z); 3];
        // Between the fingertips, and far away: free.
        assert_eq!(cloud_collisions(&g, &config, &[grasp], &at(0.0, 0.1), 3), vec![false]);
        assert_eq!(cloud_collisions(&g, &config, &[grasp], &at(0.5, 0.1), 3), vec![false]);
        // Beside the TCP, outside the open fingers (half-opening 3 cm plus the finger): free.
        assert_eq!(cloud_collisions(&g, &config, &[grasp], &at(0.06, 0.1), 3), vec![false]);
        // In the palm, 7 cm above the TCP: a collision.
        assert_eq!(cloud_collisions(&g, &config, &[grasp], &at(0.0, 0.17), 3), vec![true]);
    }
}
