//! Point queries on convex polyhedra that do not go through parry's point projection: in parry
//! 0.31, `ConvexPolyhedron::contains_point` and `project_point` reported a point 6.8 mm outside
//! a Panda finger's box hull as inside (the README's physics pitfalls). Polyhedra are tested
//! against their face planes here; other shapes use parry's own (analytic) queries.

use rapier3d::prelude::{Pose, SharedShape};

use crate::math::{Point3, Real, to_glam_point};

/// The largest signed distance of `p` beyond a face plane of polyhedron `shape` at `pose`:
/// at most 0 inside, and for a point outside a lower bound of its distance (exact when the
/// nearest feature is a face). Non-polyhedra give parry's distance (0 inside).
fn plane_distance(shape: &SharedShape, pose: &Pose, p: &Point3) -> Real {
    let q = to_glam_point(p);
    match shape.as_convex_polyhedron() {
        Some(poly) => {
            let local = pose.inverse_transform_point(q);
            let ring = poly.vertices_adj_to_face();
            poly.faces()
                .iter()
                .map(|f| f.normal.dot(local - poly.points()[ring[f.first_vertex_or_edge as usize] as usize]))
                .fold(f32::MIN, f32::max) as Real
        }
        None => shape.distance_to_point(pose, q, true) as Real,
    }
}

/// Whether convex `shape` (a polyhedron, cuboid, ball, capsule...) at `pose` contains `p`.
pub(crate) fn contains(shape: &SharedShape, pose: &Pose, p: &Point3) -> bool {
    match shape.as_convex_polyhedron() {
        Some(_) => plane_distance(shape, pose, p) <= 0.0,
        None => shape.contains_point(pose, to_glam_point(p)),
    }
}

/// A distance from `p` to `shape` at `pose` that ranks shapes by nearness: 0 inside, parts of a
/// compound by their nearest part, polyhedra by [`plane_distance`].
pub(crate) fn distance(shape: &SharedShape, pose: &Pose, p: &Point3) -> Real {
    match shape.as_compound() {
        Some(c) => c.shapes().iter().map(|(at, s)| distance(s, &(*pose * *at), p)).fold(Real::MAX, Real::min),
        None => plane_distance(shape, pose, p).max(0.0),
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::{Isometry3, Translation3, UnitQuaternion, Vector3, to_glam_pose};

    /// The Panda finger's box hull (2 x 1.2 x 5.4 cm), posed off the origin and rotated.
    fn finger() -> (SharedShape, Pose) {
        let mut pts = Vec::new();
        for x in [-0.01f32, 0.01] {
            for y in [0.0f32, 0.012] {
                for z in [0.0f32, 0.054] {
                    pts.push(rapier3d::math::Vector::new(x, y, z));
                }
            }
        }
        let pose = Isometry3::from_parts(
            Translation3::new(0.24, 0.22, 0.1),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 2.5),
        );
        (SharedShape::convex_hull(&pts).unwrap(), to_glam_pose(&pose))
    }

    fn world(pose: &Pose, x: f64, y: f64, z: f64) -> Point3 {
        let p = pose.transform_point(rapier3d::math::Vector::new(x as f32, y as f32, z as f32));
        Point3::new(p.x as f64, p.y as f64, p.z as f64)
    }

    #[test]
    fn polyhedra_contain_exactly_their_inside() {
        let (s, pose) = finger();
        assert!(contains(&s, &pose, &world(&pose, 0.0, 0.006, 0.027)));
        assert!(!contains(&s, &pose, &world(&pose, 0.0168, 0.006, 0.027)));
        assert!(!contains(&s, &pose, &world(&pose, 0.0, 0.006, -0.002)));
        let d = distance(&s, &pose, &world(&pose, 0.0168, 0.006, 0.027));
        assert!((d - 0.0068).abs() < 1e-4, "{d}");
        assert_eq!(distance(&s, &pose, &world(&pose, 0.0, 0.006, 0.027)), 0.0);
        let compound = SharedShape::compound(vec![(Pose::IDENTITY, s.clone())]);
        assert!((distance(&compound, &pose, &world(&pose, 0.0168, 0.006, 0.027)) - 0.0068).abs() < 1e-4);
    }
}
