//! What a scene must mean physically, checked on every scene loaded from a file: its numbers in
//! physical ranges, its objects on the table, neither inside it nor inside each other, and none
//! floating.

use std::path::Path;

use rapier3d::parry::query;
use rapier3d::prelude::{Pose, SharedShape};

use super::{Scene, SceneError};
use crate::math::{Real, to_glam_point, to_glam_pose};

/// Most objects one scene may hold. The paper's scenes hold 5-10; 100 leaves room for clutter
/// while bounding what one file makes `label` allocate: a 10,000-object scene passed `observe`
/// and then ran out of memory there (a 40³ TSDF and a compound collider per object).
pub const MAX_OBJECTS: usize = 100;

/// Range of an object's mass, kg. The floor is the one replicas give a reconstructed object
/// (0.1 g: a 1 cm thin-walled scan); the ceiling is 30 times a tabletop gripper's payload (the
/// Panda's 3 kg): heavier bodies against 10 g fingers are mass ratios past what rapier's solver
/// resolves, and 1e308 overflowed to an infinite f32 mass.
pub const MASS_RANGE: [Real; 2] = [1e-4, 100.0];

/// Range of a Coulomb friction coefficient (objects and the table top). Real material pairs lie
/// in 0.05-1.5 (rubber on rubber about 1.2); 0 or less has no meaning for a resting object, and
/// −1 made every grasp slip (0 candidates, exit 0).
pub const FRICTION_RANGE: [Real; 2] = [1e-3, 2.0];

/// Range of the table top's half extents, m: from a stool (5 cm) to a 10 m bench. The cameras
/// and the sampling region are sized for a tabletop; 1e308 became an infinite f32 collider on
/// which no candidate survived.
pub const TABLE_HALF_EXTENT_RANGE: [Real; 2] = [0.05, 5.0];

/// Deepest overlap accepted between two objects, or between an object and the table, m (the
/// own-objects issue's 2 mm). Settled scenes rest with contacts up to rapier's allowed linear
/// error (1 mm) deep, and the collision hulls sink face vertices by up to 1 mm more.
pub const PENETRATION_TOLERANCE: Real = 0.002;

/// Deepest an object of a replica may reach into the table, m. A replica's objects are placed
/// from noisy clouds: a hull's lowest points carry the sensor's depth noise (SimKinect at
/// 0.6-0.8 m: σ about 1.5 mm, extremes near 5 mm; test_0000's hull replica has a mug 2.2 mm
/// into the table). The upside-down mug that panicked rapier was centimetres deep. Overlap
/// between a replica's objects is not refused: it is the method's shape error (a convex hull
/// fills a mug's handle and reaches 12 mm into its neighbour on test_0000), which the
/// simulator resolves on the first step and the paper's replicas carry too.
pub const REPLICA_PENETRATION_TOLERANCE: Real = 0.01;

/// Largest gap below an object that still counts as resting on the table or on another object,
/// m. Settled scenes touch (gaps of a few µm after rounding); replicas are placed from noisy
/// clouds, whose lowest points lie a few mm above the true surface. A bottle 30 cm up is
/// floating.
pub const FLOAT_TOLERANCE: Real = 0.01;

/// Checks the numbers of one object entry (`objects[index]`) against their physical ranges,
/// before any mesh is read.
pub(crate) fn check_material(path: &Path, index: usize, mass: Real, friction: Real) -> Result<(), SceneError> {
    for (name, v, [lo, hi]) in [("mass", mass, MASS_RANGE), ("friction", friction, FRICTION_RANGE)] {
        if !(lo..=hi).contains(&v) {
            return Err(format_error(
                path,
                &format!("objects[{index}].{name}"),
                format!("value {v} must be in {lo}-{hi}"),
            ));
        }
    }
    Ok(())
}

/// Checks the table and the object count of a scene file before its objects are read.
pub(crate) fn check_table(path: &Path, table: &super::Table, objects: usize) -> Result<(), SceneError> {
    if objects > MAX_OBJECTS {
        return Err(format_error(
            path,
            "objects",
            format!("{objects} objects, more than the {MAX_OBJECTS} a scene may hold"),
        ));
    }
    let [lo, hi] = TABLE_HALF_EXTENT_RANGE;
    if !table.half_extents.iter().all(|h| (lo..=hi).contains(h)) {
        return Err(format_error(
            path,
            "table.half_extents",
            format!("value {:?} must be in {lo}-{hi} m each", table.half_extents),
        ));
    }
    let [lo, hi] = FRICTION_RANGE;
    if !(lo..=hi).contains(&table.friction) {
        return Err(format_error(path, "table.friction", format!("value {} must be in {lo}-{hi}", table.friction)));
    }
    Ok(())
}

/// Checks where `scene`'s objects stand (the scene was read from `path`): each over the table,
/// none more than [`PENETRATION_TOLERANCE`] inside the table or another object, and each resting
/// on the table or, through a chain of touching objects, on something that does. A replica's
/// objects may reach [`REPLICA_PENETRATION_TOLERANCE`] into the table and overlap each other.
pub fn validate_scene(scene: &Scene, path: &Path) -> Result<(), SceneError> {
    check_table(path, &scene.table, scene.objects.len())?;
    let replica = matches!(scene.source, super::SceneSource::Replica { .. });
    let tolerance = if replica { REPLICA_PENETRATION_TOLERANCE } else { PENETRATION_TOLERANCE };
    let [hx, hy] = scene.table.half_extents;
    let n = scene.objects.len();
    let mut boxes = Vec::with_capacity(n);
    for (i, o) in scene.objects.iter().enumerate() {
        check_material(path, i, o.model.mass, o.model.friction)?;
        let field = format!("objects[{i}].pose");
        let (lo, hi) = o.model.mesh.transformed(&o.pose).aabb();
        let (cx, cy) = ((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0);
        if !(cx.abs() <= hx && cy.abs() <= hy) {
            return Err(format_error(
                path,
                &field,
                format!(
                    "object {} is centred at ({cx:.3}, {cy:.3}) m, off the table (half extents {hx} × {hy} m)",
                    o.model.id
                ),
            ));
        }
        if lo.z < -tolerance {
            return Err(format_error(
                path,
                &field,
                format!(
                    "object {} starts {:.1} mm inside the table (its lowest point is at z = {:.4} m; upside down or sunk?)",
                    o.model.id,
                    -lo.z * 1e3,
                    lo.z
                ),
            ));
        }
        boxes.push((lo, hi));
    }
    let shapes: Vec<Option<SharedShape>> = scene.objects.iter().map(|o| pieces(&o.model.parts)).collect();
    let near = |i: usize, j: usize, margin: Real| {
        let ((a0, a1), (b0, b1)) = (&boxes[i], &boxes[j]);
        (0..3).all(|k| a0[k] - margin <= b1[k] && b0[k] - margin <= a1[k])
    };
    // touching[i]: the objects within FLOAT_TOLERANCE of object i.
    let mut touching = vec![Vec::new(); n];
    for i in 0..n {
        for j in i + 1..n {
            let (Some(si), Some(sj)) = (&shapes[i], &shapes[j]) else { continue };
            if !near(i, j, FLOAT_TOLERANCE) {
                continue;
            }
            let (pi, pj) = (to_glam_pose(&scene.objects[i].pose), to_glam_pose(&scene.objects[j].pose));
            let depth = if replica { 0.0 } else { penetration(&pi, si, &pj, sj, tolerance) };
            if depth > tolerance {
                let (a, b) = (&scene.objects[i].model.id, &scene.objects[j].model.id);
                return Err(format_error(
                    path,
                    &format!("objects[{j}].pose"),
                    format!("object {b} is {:.1} mm inside object {a} (objects[{i}])", depth * 1e3),
                ));
            }
            let cp = query::closest_points(&pi, si.as_ref(), &pj, sj.as_ref(), FLOAT_TOLERANCE as f32);
            if !matches!(cp, Ok(query::ClosestPoints::Disjoint)) {
                touching[i].push(j);
                touching[j].push(i);
            }
        }
    }
    // Supported: on the table, or touching a supported object.
    let mut supported: Vec<bool> = boxes.iter().map(|(lo, _)| lo.z <= FLOAT_TOLERANCE).collect();
    let mut todo: Vec<usize> = (0..n).filter(|&i| supported[i]).collect();
    while let Some(i) = todo.pop() {
        for &j in &touching[i] {
            if !supported[j] {
                supported[j] = true;
                todo.push(j);
            }
        }
    }
    if let Some(i) = (0..n).find(|&i| !supported[i]) {
        return Err(format_error(
            path,
            &format!("objects[{i}].pose"),
            format!(
                "object {} floats: its lowest point is {:.3} m above the table and it touches no object that rests there",
                scene.objects[i].model.id, boxes[i].0.z
            ),
        ));
    }
    Ok(())
}

/// The compound of an object's convex pieces as decomposed (the simulator's collision hulls
/// lie within 0.5 mm inside them); `None` when no piece has volume.
fn pieces(parts: &[crate::mesh::TriMesh]) -> Option<SharedShape> {
    let shapes: Vec<_> = parts
        .iter()
        .filter_map(|p| {
            let pts: Vec<_> = p.vertices.iter().map(to_glam_point).collect();
            SharedShape::convex_hull(&pts).map(|s| (Pose::IDENTITY, s))
        })
        .collect();
    (!shapes.is_empty()).then(|| SharedShape::compound(shapes))
}

/// How deep two posed compounds overlap, m (0 when apart or touching).
fn penetration(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape, tolerance: Real) -> Real {
    let depth = |p2: &Pose| match query::contact(p1, s1.as_ref(), p2, s2.as_ref(), 0.0) {
        Ok(Some(c)) => -c.dist as Real,
        _ => 0.0,
    };
    let d = depth(p2);
    if d > tolerance || !query::intersection_test(p1, s1.as_ref(), p2, s2.as_ref()).is_ok_and(|t| t.intersecting) {
        return d;
    }
    // EPA reports a depth of 0 for two pieces at exactly one place (one object's entry copied
    // onto another's); a shift of a few µm, far below the tolerance, gives it a direction.
    let mut shifted = *p2;
    shifted.translation += rapier3d::math::Vector::new(3e-6, 2e-6, 1e-6);
    d.max(depth(&shifted))
}

fn format_error(path: &Path, field: &str, reason: String) -> SceneError {
    SceneError::Format { path: path.to_path_buf(), field: field.into(), reason }
}

/// The lowest point of `points` posed at `pose`, for tests.
#[cfg(test)]
fn lowest(points: &[crate::math::Point3], pose: &crate::math::Isometry3) -> Real {
    points.iter().map(|p| (pose * p).z).fold(Real::INFINITY, Real::min)
}

#[cfg(test)]
pub(crate) mod test {
    use std::sync::Arc;

    use super::*;
    use crate::math::{Isometry3, Point3, Vector3};
    use crate::objects::{Category, ObjectModel};
    use crate::scene::{SceneObject, SceneSource, Table};

    /// A 4 cm cube standing on z = 0, centred in x and y, one piece.
    pub(crate) fn cube(id: &str) -> Arc<ObjectModel> {
        let h = 0.02;
        let mut vertices = Vec::new();
        for &x in &[-h, h] {
            for &y in &[-h, h] {
                for &z in &[0.0, 2.0 * h] {
                    vertices.push(Point3::new(x, y, z));
                }
            }
        }
        let triangles = vec![
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ];
        let mesh = crate::mesh::TriMesh { vertices, triangles };
        Arc::new(ObjectModel {
            id: id.into(),
            category: Category::Can,
            parts: vec![mesh.clone()],
            mesh,
            mass: 0.1,
            friction: 0.5,
        })
    }

    /// A ground-truth scene of cubes at `poses`.
    pub(crate) fn scene(poses: &[Isometry3]) -> Scene {
        Scene {
            id: "t".into(),
            source: SceneSource::GroundTruth,
            seed: 0,
            table: Table::default(),
            objects: poses
                .iter()
                .enumerate()
                .map(|(i, p)| SceneObject { pose: *p, model: cube(&format!("cube_{i}")) })
                .collect(),
        }
    }

    fn check(poses: &[Isometry3]) -> Result<(), String> {
        validate_scene(&scene(poses), Path::new("s.json")).map_err(|e| e.to_string())
    }

    #[test]
    fn regress_resting_and_stacked_objects_pass() {
        let t = |x, y, z| Isometry3::translation(x, y, z);
        check(&[t(0.0, 0.0, 0.0), t(0.1, 0.0, 0.0)]).unwrap();
        // A cube on a cube, and one on that: supported through the chain.
        check(&[t(0.0, 0.0, 0.0), t(0.0, 0.0, 0.04), t(0.0, 0.0, 0.08)]).unwrap();
        // Within tolerance: 1 mm into the table, 1 mm into a neighbour, 5 mm above the table.
        check(&[t(0.0, 0.0, -0.001), t(0.039, 0.0, 0.005)]).unwrap();
    }

    #[test]
    fn regress_shipped_scenes_pass() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/default");
        assert_eq!(crate::scene::load_scene_dir(&dir).unwrap().len(), 5);
    }

    #[test]
    fn regress_object_inside_the_table_is_refused() {
        // The mug turned upside down into the table: rapier panicked (`stale ContactRef
        // manifold ordinal`); the validator refuses it before any world is built.
        let flipped = Isometry3::new(Vector3::zeros(), Vector3::x() * std::f64::consts::PI);
        assert!(lowest(&cube("c").mesh.vertices, &flipped) < -0.03);
        let e = check(&[flipped]).unwrap_err();
        assert!(e.contains("objects[0].pose") && e.contains("inside the table"), "{e}");
        let e = check(&[Isometry3::translation(0.0, 0.0, -0.01)]).unwrap_err();
        assert!(e.contains("10.0 mm inside the table"), "{e}");
    }

    #[test]
    fn regress_interpenetrating_objects_are_refused() {
        let e = check(&[Isometry3::translation(0.0, 0.0, 0.0), Isometry3::translation(0.03, 0.0, 0.0)]).unwrap_err();
        assert!(e.contains("objects[1].pose") && e.contains("10.0 mm inside object cube_0"), "{e}");
        let same = Isometry3::translation(0.0, 0.0, 0.0);
        assert!(check(&[same, same]).unwrap_err().contains("inside object"));
    }

    #[test]
    fn regress_replicas_may_overlap_each_other_but_not_sink() {
        let mut s = scene(&[Isometry3::translation(0.0, 0.0, -0.005), Isometry3::translation(0.03, 0.0, 0.0)]);
        s.source = SceneSource::Replica { scene: "t".into(), method: "hull".into(), notes: Vec::new() };
        validate_scene(&s, Path::new("r.json")).unwrap();
        s.objects[0].pose = Isometry3::translation(0.0, 0.0, -0.02);
        let e = validate_scene(&s, Path::new("r.json")).unwrap_err().to_string();
        assert!(e.contains("20.0 mm inside the table"), "{e}");
        s.objects[1].pose = Isometry3::translation(0.03, 0.0, 0.3);
        s.objects[0].pose = Isometry3::identity();
        assert!(validate_scene(&s, Path::new("r.json")).unwrap_err().to_string().contains("floats"));
    }

    #[test]
    fn regress_floating_objects_are_refused() {
        let e = check(&[Isometry3::translation(0.0, 0.0, 0.3)]).unwrap_err();
        assert!(e.contains("floats") && e.contains("0.300 m above"), "{e}");
        // Two floating together do not hold each other up.
        let e = check(&[
            Isometry3::translation(0.2, 0.0, 0.0),
            Isometry3::translation(0.0, 0.0, 0.3),
            Isometry3::translation(0.0, 0.0, 0.34),
        ])
        .unwrap_err();
        assert!(e.contains("floats"), "{e}");
    }

    #[test]
    fn regress_off_table_and_bad_numbers_are_refused() {
        let e = check(&[Isometry3::translation(0.6, 0.0, 0.0)]).unwrap_err();
        assert!(e.contains("off the table"), "{e}");
        let mut s = scene(&[Isometry3::identity()]);
        for (half, friction) in [([0.5, 1e308], 0.8), ([0.5, 0.5], -1.0), ([0.5, 0.5], Real::NAN), ([0.0, 0.5], 0.8)] {
            s.table = Table { half_extents: half, friction };
            let e = validate_scene(&s, Path::new("s.json")).unwrap_err().to_string();
            assert!(e.contains("table."), "{e}");
        }
        for (mass, friction) in [(1e308, 0.5), (Real::NAN, 0.5), (0.0, 0.5), (0.1, -1.0), (0.1, Real::INFINITY)] {
            let e = check_material(Path::new("s.json"), 3, mass, friction).unwrap_err().to_string();
            assert!(e.contains("objects[3].") && e.contains("must be in"), "{e}");
        }
        let e = check_table(Path::new("s.json"), &Table::default(), 10_000).unwrap_err().to_string();
        assert!(e.contains("10000 objects"), "{e}");
    }
}
