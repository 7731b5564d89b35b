//! Measurements on a gripper's collision geometry by forward kinematics: where the pads are,
//! how far apart, and which way they close. Derivation, validation and the force rule share them.

use rapier3d::prelude::SharedShape;

use super::GripperLink;
use crate::math::{Isometry3, Point3, Real, Vector3};

/// How far back from the fingertips the pads' contact faces are looked for, m. Contact happens
/// on a finger's last few centimetres, and finger roots often carry blocks that reach across the
/// middle (Baxter's electric gripper: 5 cm wide at the root, 1 cm at the tip).
pub const PAD_REACH: Real = 0.04;

/// Points that span a collision shape, in its own frame: hull vertices, a box's corners, the
/// extreme points of a ball or a capsule along the frame's axes.
pub fn shape_points(shape: &SharedShape) -> Vec<Point3> {
    let p = |v: rapier3d::math::Vector| Point3::new(v.x as Real, v.y as Real, v.z as Real);
    if let Some(c) = shape.as_convex_polyhedron() {
        return c.points().iter().map(|v| p(*v)).collect();
    }
    let axes = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()];
    if let Some(b) = shape.as_cuboid() {
        let h = b.half_extents;
        let mut out = Vec::with_capacity(8);
        for k in 0..8 {
            let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
            out.push(Point3::new(s(1) * h.x as Real, s(2) * h.y as Real, s(4) * h.z as Real));
        }
        return out;
    }
    if let Some(b) = shape.as_ball() {
        return axes.iter().map(|a| Point3::from(a * b.radius as Real)).collect();
    }
    if let Some(c) = shape.as_capsule() {
        let r = c.radius as Real;
        return [c.segment.a, c.segment.b].iter().flat_map(|e| axes.iter().map(move |a| p(*e) + a * r)).collect();
    }
    let aabb = shape.compute_local_aabb();
    vec![p(aabb.mins), p(aabb.maxs)]
}

/// Every collision point of `link` placed at `pose`.
pub fn link_points(link: &GripperLink, pose: &Isometry3) -> Vec<Point3> {
    link.shapes.iter().flat_map(|(at, s)| shape_points(s).into_iter().map(move |q| pose * at * q)).collect()
}

/// The mean of `points` (the origin for none).
pub fn centroid(points: &[Point3]) -> Point3 {
    if points.is_empty() {
        return Point3::origin();
    }
    Point3::from(points.iter().map(|p| p.coords).sum::<Vector3>() / points.len() as Real)
}

/// The two pads in one frame, measured along a closing direction `x`.
#[derive(Clone, Debug)]
pub struct Pads {
    /// Each pad's collision points.
    pub points: [Vec<Point3>; 2],
    /// Each pad's centroid.
    pub centroid: [Point3; 2],
    /// +1 or −1: the side of the mid-point each pad is on, along `x`.
    pub side: [Real; 2],
    /// Each pad's innermost coordinate along `x` (towards the other pad), near the tips.
    pub inner: [Real; 2],
    /// The furthest coordinate of either pad along `z`: the fingertips.
    pub tip: Real,
    /// The smallest and largest corner of the box around both pads' points within
    /// [`PAD_REACH`] of the tips.
    pub distal: [Point3; 2],
}

impl Pads {
    /// Measures the finger links `fingers` placed at `poses`, along unit `x` (closing), with the
    /// contact faces looked for within [`PAD_REACH`] of the tips along unit `z` (approach).
    pub fn measure(links: &[GripperLink], poses: &[Isometry3], fingers: [usize; 2], x: &Vector3, z: &Vector3) -> Pads {
        let points = fingers.map(|f| link_points(&links[f], &poses[f]));
        let centroid = [centroid(&points[0]), centroid(&points[1])];
        let mid = (centroid[0].coords + centroid[1].coords) / 2.0;
        let side = centroid.map(|c| if (c.coords - mid).dot(x) >= 0.0 { 1.0 } else { -1.0 });
        let tip = points.iter().flatten().map(|p| p.coords.dot(z)).fold(Real::NEG_INFINITY, Real::max);
        let distal = |p: &&Point3| p.coords.dot(z) >= tip - PAD_REACH;
        let mut inner = [0.0; 2];
        let (mut lo, mut hi) = (Vector3::repeat(Real::INFINITY), Vector3::repeat(Real::NEG_INFINITY));
        for s in 0..2 {
            // Innermost = smallest signed distance outwards from the middle.
            let out = |p: &Point3| side[s] * (p.coords - mid).dot(x);
            let least = points[s].iter().filter(distal).map(out).fold(Real::INFINITY, Real::min);
            inner[s] = mid.dot(x) + side[s] * least;
            for p in points[s].iter().filter(distal) {
                lo = lo.inf(&p.coords);
                hi = hi.sup(&p.coords);
            }
        }
        Pads { points, centroid, side, inner, tip, distal: [Point3::from(lo), Point3::from(hi)] }
    }

    /// The gap between the contact faces along `x`, m (negative when they overlap).
    pub fn gap(&self) -> Real {
        self.side[0] * (self.inner[0] - self.inner[1])
    }
}
