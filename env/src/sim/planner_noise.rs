//! A seeded RRT-Connect planner for the floating gripper, and the tracking error of following
//! its path: the stochastic part of a grasp label (the paper's MPlib planner).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rapier3d::parry::query::{self, ShapeCastOptions};
use rapier3d::prelude::{Pose, SharedShape, Vector};

use super::PlannerParams;
use crate::math::{Isometry3, Point3, Real, Translation3, UnitQuaternion, Vector3, to_glam_pose, to_glam_vector};

/// Poses along an edge are checked this far apart, m in the pose metric.
const EDGE_RESOLUTION: Real = 0.01;

/// Static shapes the gripper must avoid, with bounding spheres to skip far pairs cheaply.
pub(crate) struct CollisionScene {
    shapes: Vec<(Pose, SharedShape, Point3, Real)>,
}

/// The gripper's shapes in the grasp frame at a fixed opening.
pub(crate) struct GripperShape {
    shapes: Vec<(Isometry3, SharedShape, Point3, Real)>,
}

/// The bounding sphere of `shape` placed at `pose`: its centre (a point, so the pose's
/// translation applies) and radius.
fn bounding(pose: &Isometry3, shape: &SharedShape) -> (Point3, Real) {
    let s = shape.compute_local_bounding_sphere();
    let c = s.center();
    (pose * Point3::new(c.x as Real, c.y as Real, c.z as Real), s.radius() as Real)
}

impl CollisionScene {
    pub(crate) fn new(shapes: Vec<(Isometry3, SharedShape)>) -> CollisionScene {
        let shapes = shapes
            .into_iter()
            .map(|(p, s)| {
                let (c, r) = bounding(&p, &s);
                (to_glam_pose(&p), s, c, r)
            })
            .collect();
        CollisionScene { shapes }
    }
}

impl GripperShape {
    pub(crate) fn new(shapes: Vec<(Isometry3, SharedShape)>) -> GripperShape {
        let shapes = shapes
            .into_iter()
            .map(|(p, s)| {
                let (c, r) = bounding(&p, &s);
                (p, s, c, r)
            })
            .collect();
        GripperShape { shapes }
    }

    /// A sphere in the grasp frame that holds every shape: (centre, radius).
    pub(crate) fn bounds(&self) -> (Point3, Real) {
        let n = self.shapes.len().max(1) as Real;
        let centre = Point3::from(self.shapes.iter().map(|(_, _, c, _)| c.coords).sum::<Vector3>() / n);
        let radius = self.shapes.iter().map(|(_, _, c, r)| (c - centre).norm() + r).fold(0.0, Real::max);
        (centre, radius)
    }

    /// How many of `points` lie inside the gripper with its grasp frame at `tcp`.
    pub(crate) fn points_inside(&self, tcp: &Isometry3, points: &[Point3]) -> usize {
        let placed: Vec<_> =
            self.shapes.iter().map(|(local, s, c, r)| (to_glam_pose(&(tcp * local)), s, tcp * c, *r)).collect();
        points
            .iter()
            .filter(|p| {
                placed.iter().any(|(pose, s, c, r)| (*p - c).norm() <= *r && super::shape_query::contains(s, pose, p))
            })
            .count()
    }

    /// Whether the gripper, with its grasp frame at `tcp`, intersects any scene shape.
    pub(crate) fn hits(&self, scene: &CollisionScene, tcp: &Isometry3) -> bool {
        self.shapes.iter().any(|(local, gs, gc, gr)| {
            let at = tcp * local;
            let centre = tcp * gc;
            let pose = to_glam_pose(&at);
            scene.shapes.iter().any(|(sp, ss, sc, sr)| {
                (centre - sc).norm() <= gr + sr
                    && query::intersection_test(&pose, gs.as_ref(), sp, ss.as_ref()).map_or(true, |i| i.intersecting)
            })
        })
    }

    /// How far the gripper, moved in a straight line from `tcp` by `shift` (world frame, the
    /// orientation held), gets before it first comes within `margin` of a scene shape, as a
    /// fraction of `shift`: 1 when it never does (parry's exact shape cast, not samples).
    pub(crate) fn free_fraction(&self, scene: &CollisionScene, tcp: &Isometry3, shift: &Vector3, margin: Real) -> Real {
        let velocity = to_glam_vector(shift);
        let options = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: margin as f32,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        };
        let mut free: Real = 1.0;
        for (local, gs, gc, gr) in &self.shapes {
            let pose = to_glam_pose(&(tcp * local));
            let centre = tcp * gc;
            for (sp, ss, sc, sr) in &scene.shapes {
                if segment_point_distance(&centre, shift, sc) > gr + sr + margin {
                    continue;
                }
                let toi = match query::cast_shapes(&pose, velocity, gs.as_ref(), sp, Vector::ZERO, ss.as_ref(), options)
                {
                    Ok(hit) => hit.map_or(1.0, |h| h.time_of_impact as Real),
                    Err(_) => 0.0,
                };
                free = free.min(toi);
            }
        }
        free
    }
}

/// Distance from `p` to the segment from `a` to `a + d`.
fn segment_point_distance(a: &Point3, d: &Vector3, p: &Point3) -> Real {
    let t = if d.norm_squared() > 0.0 { ((p - a).dot(d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + d * t)).norm()
}

fn pose_distance(a: &Isometry3, b: &Isometry3, w: Real) -> Real {
    (a.translation.vector - b.translation.vector).norm() + w * a.rotation.angle_to(&b.rotation)
}

fn interpolate(a: &Isometry3, b: &Isometry3, t: Real) -> Isometry3 {
    let p = a.translation.vector.lerp(&b.translation.vector, t);
    let r = a.rotation.try_slerp(&b.rotation, t, 1e-9).unwrap_or(a.rotation);
    Isometry3::from_parts(Translation3::from(p), r)
}

/// A standard normal draw (Box–Muller), so that no distribution crate is needed.
pub(crate) fn gaussian(rng: &mut ChaCha8Rng) -> Real {
    let u1: Real = rng.random::<Real>().max(1e-300);
    let u2: Real = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn uniform_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion {
    // Shoemake's subgroup algorithm: uniform on SO(3).
    let (u1, u2, u3): (Real, Real, Real) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let (t2, t3) = (std::f64::consts::TAU * u2, std::f64::consts::TAU * u3);
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(b * t3.cos(), a * t2.sin(), a * t2.cos(), b * t3.sin()))
}

struct Node {
    pose: Isometry3,
    parent: usize,
}

/// RRT-Connect in SE(3) from `start` to `goal` inside the box `bounds` (min, max corner).
/// Returns the path (both ends included) or `None` after `max_iterations`.
pub(crate) fn plan_rrt_connect(
    start: &Isometry3,
    goal: &Isometry3,
    is_free: &dyn Fn(&Isometry3) -> bool,
    bounds: (Vector3, Vector3),
    params: &PlannerParams,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<Isometry3>> {
    let w = params.rotation_weight;
    let edge_free = |a: &Isometry3, b: &Isometry3| {
        let n = (pose_distance(a, b, w) / EDGE_RESOLUTION).ceil().max(1.0) as usize;
        (1..=n).all(|i| is_free(&interpolate(a, b, i as Real / n as Real)))
    };
    if !is_free(start) || !is_free(goal) {
        return None;
    }
    if edge_free(start, goal) {
        return Some(vec![*start, *goal]);
    }
    let mut trees = [vec![Node { pose: *start, parent: 0 }], vec![Node { pose: *goal, parent: 0 }]];
    // Extends `tree` one step towards `target`; returns the new node, or None when blocked.
    let extend = |tree: &mut Vec<Node>, target: &Isometry3| -> Option<(usize, bool)> {
        let (near, d) = tree
            .iter()
            .enumerate()
            .map(|(i, n)| (i, pose_distance(&n.pose, target, w)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let reached = d <= params.step;
        let new = if reached { *target } else { interpolate(&tree[near].pose, target, params.step / d) };
        if !edge_free(&tree[near].pose, &new) {
            return None;
        }
        tree.push(Node { pose: new, parent: near });
        Some((tree.len() - 1, reached))
    };
    let mut a = 0;
    for _ in 0..params.max_iterations {
        let sample = if rng.random::<Real>() < 0.1 {
            if a == 0 { *goal } else { *start }
        } else {
            let p = Vector3::new(
                rng.random_range(bounds.0.x..=bounds.1.x),
                rng.random_range(bounds.0.y..=bounds.1.y),
                rng.random_range(bounds.0.z..=bounds.1.z),
            );
            Isometry3::from_parts(Translation3::from(p), uniform_rotation(rng))
        };
        let [ta, tb] = &mut trees;
        let (ta, tb) = if a == 0 { (ta, tb) } else { (tb, ta) };
        if let Some((new, _)) = extend(ta, &sample) {
            let target = ta[new].pose;
            // Connect: grow the other tree towards the new node until it arrives or is blocked.
            while let Some((nb, reached)) = extend(tb, &target) {
                if reached {
                    let chain = |t: &Vec<Node>, mut i: usize| {
                        let mut out = vec![t[i].pose];
                        while i != 0 {
                            i = t[i].parent;
                            out.push(t[i].pose);
                        }
                        out
                    };
                    let (mut from_a, from_b) = (chain(ta, new), chain(tb, nb));
                    from_a.reverse();
                    from_a.extend(from_b.into_iter().skip(1));
                    if a == 1 {
                        from_a.reverse();
                    }
                    return Some(from_a);
                }
            }
        }
        a = 1 - a;
    }
    None
}

/// Length of a path in the pose metric, m.
pub(crate) fn path_length(path: &[Isometry3], rotation_weight: Real) -> Real {
    path.windows(2).map(|p| pose_distance(&p[0], &p[1], rotation_weight)).sum()
}

/// The offset between the commanded and the reached grasp pose after following a path of
/// `length` m: a fixed error plus a drift that grows with the path, all times `noise_scale`.
pub(crate) fn tracking_error(length: Real, params: &PlannerParams, rng: &mut ChaCha8Rng) -> (Vector3, Vector3) {
    let s = params.noise_scale;
    let sp = s * (params.position_sigma.powi(2) + (params.drift_per_metre * length).powi(2)).sqrt();
    let sr = s * params.rotation_sigma;
    let mut v = || Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng));
    // Tails are clipped at 3 σ: a planner that is 5 σ off would be a bug, not noise.
    let clip = |x: Vector3| x.map(|c| c.clamp(-3.0, 3.0));
    (clip(v()) * sp, clip(v()) * sr)
}
