use std::collections::HashMap;
use std::sync::{LazyLock, Mutex};

use rapier3d::prelude::*;

use rapier3d::parry::query::{DefaultQueryDispatcher, QueryDispatcher};

use super::SimError;
use super::piece_dispatcher::PieceDispatcher;
use crate::math::{Isometry3, from_glam_pose, to_glam_point, to_glam_pose};
use crate::scene::Scene;

/// Integration settings of every r2s2r world.
///
/// The defaults are the ones that grip reliably in rapier 0.36 (see `reference/rust_stack.md`):
/// stiff contacts, four solver iterations, 240 Hz.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldParams {
    /// Time step, s (default 1/240).
    pub dt: f32,
    /// Contact spring natural frequency, Hz (default 120; rapier's 30 lets light fingers sink in).
    pub contact_frequency: f32,
    /// Solver iterations (default 4; 2 lets off-centre grasps slip, more buys nothing).
    pub solver_iterations: usize,
    /// How far, m, a pair of colliders may move relative to each other before rapier recomputes
    /// their contacts instead of reusing the last ones (default 0.001; 0 always recomputes).
    /// rapier's own 5 cm suits metre-sized game objects: at grasp scale it froze a finger's
    /// contacts for its whole closing stroke, and 46% of trials succeeded where fresh contacts
    /// give 70% (`label_outcomes_do_not_depend_on_the_free_approach`).
    pub contact_recycle_distance: f32,
    /// Gap, m, inside which rapier tracks a pair's contacts and hands them to the solver as
    /// speculative constraints (default 0.003). rapier's 0.02 tracks every convex piece within
    /// 2 cm of a finger and cost a third of a trial's time; at 0.002, a millimetre over the
    /// recycled contacts' reach, the Robotiq's linkage pads held a 6 cm can at 1 of 5 grasp
    /// depths, and at 0.003 at all 5.
    pub contact_prediction_distance: f32,
    /// Longest prediction, m, for a pair moving fast: a dynamic body's pairs predict as far as
    /// the body moves in a step, up to this (rapier's soft CCD; default 0.02, an object falling
    /// at 4.8 m/s at 240 Hz).
    pub fast_prediction_distance: f32,
    /// Gravity along z, m/s² (default −9.81).
    pub gravity: f32,
    /// Half thickness of the table slab below z = 0, m (default 0.025).
    pub table_half_thickness: f32,
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            dt: 1.0 / 240.0,
            contact_frequency: 120.0,
            solver_iterations: 4,
            contact_recycle_distance: 0.001,
            contact_prediction_distance: 0.003,
            fast_prediction_distance: 0.02,
            gravity: -9.81,
            table_half_thickness: 0.025,
        }
    }
}

impl WorldParams {
    /// Sets rapier's integration parameters to these settings (gravity is the world's own).
    pub fn apply(&self, ip: &mut IntegrationParameters) {
        ip.dt = self.dt;
        ip.contact_softness.natural_frequency = self.contact_frequency;
        ip.static_contact_softness.natural_frequency = 2.0 * self.contact_frequency;
        ip.num_solver_iterations = self.solver_iterations;
        // rapier 0.36 sweeps every "fast" dynamic body each step, and rebuilds the mass
        // properties of each convex piece to do it: two thirds of a mug trial's time. Nothing in
        // a grasp moves more than a millimetre a step, so there is nothing to tunnel.
        ip.max_ccd_substeps = 0;
        ip.contact_recycling = self.contact_recycle_distance > 0.0;
        ip.normalized_contact_recycle_distance = self.contact_recycle_distance / ip.length_unit;
        ip.normalized_prediction_distance = self.contact_prediction_distance / ip.length_unit;
    }

    /// A dynamic body whose contacts are predicted as these settings say.
    pub fn dynamic_body(&self) -> RigidBodyBuilder {
        RigidBodyBuilder::dynamic().soft_ccd_prediction(self.fast_prediction_distance)
    }
}

/// A rapier world holding a scene: a fixed table and one dynamic body per object.
pub struct SceneWorld {
    /// The rapier world.
    pub world: PhysicsWorld,
    /// The table's collider.
    pub table: ColliderHandle,
    /// One body per scene object, in the scene's order.
    pub bodies: Vec<RigidBodyHandle>,
    /// One compound collider per scene object, in the scene's order.
    pub colliders: Vec<ColliderHandle>,
}

impl SceneWorld {
    /// Builds the world. Each object's collider is the compound of its convex pieces, with the
    /// object's mass spread uniformly over them.
    pub fn build(scene: &Scene, params: &WorldParams) -> Result<SceneWorld, SimError> {
        let mut world = PhysicsWorld::new();
        world.narrow_phase = NarrowPhase::with_query_dispatcher(PieceDispatcher.chain(DefaultQueryDispatcher));
        world.gravity = Vector::new(0.0, 0.0, params.gravity);
        params.apply(&mut world.integration_parameters);

        let [hx, hy] = scene.table.half_extents;
        let h = params.table_half_thickness;
        let table_body = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -h)));
        let table = world.insert_collider(
            ColliderBuilder::cuboid(hx as f32, hy as f32, h).friction(scene.table.friction as f32),
            Some(table_body),
        );
        let mut bodies = Vec::with_capacity(scene.objects.len());
        let mut colliders = Vec::with_capacity(scene.objects.len());
        for (i, obj) in scene.objects.iter().enumerate() {
            let m = &obj.model;
            for (field, value) in [("mass", m.mass), ("friction", m.friction)] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(SimError::BadMaterial { object: m.id.clone(), field, value });
                }
            }
            let shape = compound_shape(m)?;
            let body = world.insert_body(params.dynamic_body().pose(to_glam_pose(&obj.pose)).user_data(i as u128));
            let col = world.insert_collider(
                ColliderBuilder::new(shape).mass(m.mass as f32).friction(m.friction as f32).user_data(i as u128),
                Some(body),
            );
            bodies.push(body);
            colliders.push(col);
        }
        Ok(SceneWorld { world, table, bodies, colliders })
    }

    /// The current pose of object `i`.
    pub fn pose(&self, i: usize) -> Isometry3 {
        from_glam_pose(self.world.bodies[self.bodies[i]].position())
    }

    /// Steps the world until every object sleeps, at most `max_steps` times; whether they all do.
    pub fn step_until_asleep(&mut self, max_steps: usize) -> bool {
        let asleep = |sw: &SceneWorld| sw.bodies.iter().all(|h| sw.world.bodies[*h].is_sleeping());
        for _ in 0..max_steps {
            if asleep(self) {
                return true;
            }
            self.world.step();
        }
        asleep(self)
    }

    /// The largest linear speed (m/s) and angular speed (rad/s) over all objects.
    pub fn max_speeds(&self) -> (f32, f32) {
        self.bodies.iter().fold((0.0f32, 0.0f32), |(v, w), h| {
            let b = &self.world.bodies[*h];
            (v.max(b.linvel().length()), w.max(b.angvel().length()))
        })
    }
}

/// Most vertices a hull face may have. parry 0.31 builds a face's contact patch from its
/// first four vertices only (`ConvexPolyhedron::local_support_feature`), so a can resting on
/// its 40-gon base is held up on one side and rocks at ~3 rad/s; see
/// `env/tests/regress_hull_face_jitter.rs`.
pub const MAX_FACE_VERTICES: usize = 4;

/// The compound of an object's convex pieces, each made safe to rest on a face.
pub(crate) fn compound_shape(model: &crate::objects::ObjectModel) -> Result<SharedShape, SimError> {
    let mut shapes = Vec::with_capacity(model.parts.len());
    for (k, part) in model.parts.iter().enumerate() {
        let pts: Vec<Vector> = part.vertices.iter().map(to_glam_point).collect();
        let hull = collision_hull(&pts).ok_or_else(|| SimError::DegeneratePart {
            object: model.id.clone(),
            part: k,
            points: pts.len(),
        })?;
        shapes.push((Pose::IDENTITY, hull));
    }
    if shapes.is_empty() {
        return Err(SimError::DegeneratePart { object: model.id.clone(), part: 0, points: 0 });
    }
    Ok(SharedShape::compound(shapes))
}

/// Farthest a collision hull may lie inside the piece it stands for, m: a 6.6 cm can becomes
/// an 18-gon prism instead of an 80-gon one, and parry's support queries scan every vertex.
pub const HULL_TOLERANCE: f32 = 5e-4;

/// A piece's collision shape: [`resting_hull`] of the fewest of its hull vertices, greedily
/// chosen, whose hull has every dropped vertex within [`HULL_TOLERANCE`] of it.
///
/// Remembered per process by the points' exact bits: the greedy choice costs ~45 ms per object
/// (14x the plain hull), and one scene's objects are built into a world several times (sampling,
/// settling, the trial world, each rearranged or cleared env episode).
pub fn collision_hull(points: &[Vector]) -> Option<SharedShape> {
    static MADE: LazyLock<Mutex<HashMap<Vec<u32>, Option<SharedShape>>>> = LazyLock::new(Default::default);
    let key: Vec<u32> = points.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect();
    if let Some(made) = MADE.lock().expect("hull cache lock").get(&key) {
        return made.clone();
    }
    // Built outside the lock, so that threads building different objects do not wait.
    let made = hull_subset(points, HULL_TOLERANCE).and_then(|pts| resting_hull(&pts));
    MADE.lock().expect("hull cache lock").entry(key).or_insert(made).clone()
}

/// Vertices of the convex hull of `points` that keep every other hull vertex within `tol` of
/// their own hull: seeded with spread-out vertices, then the worst one added until none is off
/// by more (the greedy order quickhull itself uses). Deterministic; ties go to the lower index.
fn hull_subset(points: &[Vector], tol: f32) -> Option<Vec<Vector>> {
    /// Seed vertices; fewer than four could be coplanar.
    const SEED: usize = 8;
    let full = SharedShape::convex_hull(points)?;
    let all = full.as_convex_polyhedron()?.points();
    if all.len() <= SEED {
        return Some(all.to_vec());
    }
    let mut keep = farthest_points(all, 0, SEED);
    loop {
        let subset: Vec<Vector> = keep.iter().map(|&i| all[i]).collect();
        let Some(planes) = face_planes(&subset) else {
            // Coplanar seeds: fall back to the whole hull rather than guess.
            return Some(all.to_vec());
        };
        let off: Vec<f32> =
            all.iter().map(|p| planes.iter().map(|(n, d)| n.dot(*p) - d).fold(f32::MIN, f32::max)).collect();
        let worst = argmax(&off);
        if off[worst] <= tol || keep.len() == all.len() {
            return Some(subset);
        }
        keep.push(worst);
    }
}

/// The outward face planes `(normal, offset)` of the convex hull of `points`, if it has volume.
/// How far a point lies outside is its largest signed distance to them: parry's GJK point query
/// put a hull's own near-collinear vertex 4.4 mm away from it.
fn face_planes(points: &[Vector]) -> Option<Vec<(Vector, f32)>> {
    let (v, t) = rapier3d::parry::transformation::convex_hull(points);
    if t.len() < 4 {
        return None;
    }
    let inside = v.iter().copied().sum::<Vector>() / v.len() as f32;
    let planes: Vec<(Vector, f32)> = t
        .iter()
        .filter_map(|&[a, b, c]| {
            let (a, b, c) = (v[a as usize], v[b as usize], v[c as usize]);
            let n = (b - a).cross(c - a).try_normalize()?;
            let n = if n.dot(inside - a) > 0.0 { -n } else { n };
            Some((n, n.dot(a)))
        })
        .collect();
    (planes.len() >= 4).then_some(planes)
}

/// Index of the largest value, the first on ties.
fn argmax(v: &[f32]) -> usize {
    v.iter().enumerate().fold(0, |best, (i, x)| if *x > v[best] { i } else { best })
}

/// Indices of `k` of `points` spread over them: `first`, then each time the point farthest
/// from those already picked (the first on ties).
fn farthest_points(points: &[Vector], first: usize, k: usize) -> Vec<usize> {
    let mut picked = vec![first];
    let mut gap: Vec<f32> = points.iter().map(|p| (*p - points[first]).length_squared()).collect();
    while picked.len() < k {
        let next = argmax(&gap);
        picked.push(next);
        gap.iter_mut().zip(points).for_each(|(g, p)| *g = g.min((*p - points[next]).length_squared()));
    }
    picked
}

/// The convex hull of `points`, reshaped so that no face has more than
/// [`MAX_FACE_VERTICES`] vertices: on a larger face four vertices spread over it are kept
/// and the others are sunk into the solid by at most 0.5 mm, which turns the face into a
/// quadrilateral with a narrow bevel around it.
pub fn resting_hull(points: &[Vector]) -> Option<SharedShape> {
    let shape = SharedShape::convex_hull(points)?;
    let poly = shape.as_convex_polyhedron()?;
    let adj = poly.vertices_adj_to_face();
    let mut pts = points.to_vec();
    let mut changed = false;
    // One pass over the original faces: sinking the vertices of one face must not be undone or
    // compounded by the bevel faces it creates.
    for face in poly.faces().iter().filter(|f| f.num_vertices_or_edges as usize > MAX_FACE_VERTICES) {
        let first = face.first_vertex_or_edge as usize;
        let n = face.num_vertices_or_edges as usize;
        let ring: Vec<Vector> = adj[first..first + n].iter().map(|&v| poly.points()[v as usize]).collect();
        let centre = ring.iter().copied().sum::<Vector>() / n as f32;
        let size = ring.iter().map(|p| (*p - centre).length()).fold(0.0, f32::max);
        let sink = (0.02 * size).min(1e-3);
        // Picked by position, not by place in the ring, so the quad stays wide on faces whose
        // vertices bunch up (places 0, n/4, n/2, 3n/4 of a simplified hull's base once left a
        // can standing on a sliver, tilted 3.6°).
        let far = argmax(&ring.iter().map(|p| (*p - centre).length_squared()).collect::<Vec<_>>());
        let kept = farthest_points(&ring, far, 4);
        for (i, r) in ring.iter().enumerate() {
            if kept.contains(&i) {
                continue;
            }
            for p in pts.iter_mut().filter(|p| (**p - *r).length_squared() < 1e-12) {
                *p -= face.normal * sink;
                changed = true;
            }
        }
    }
    if changed { SharedShape::convex_hull(&pts) } else { Some(shape) }
}

#[cfg(test)]
mod test {
    use super::*;

    /// An 80-gon prism, 4.3 cm in radius and 12 cm tall, with a 2.7 mm bevel at its foot.
    fn fine_can() -> Vec<Vector> {
        let ring = |r: f32, z: f32| {
            (0..80).map(move |j| {
                let a = std::f32::consts::TAU * j as f32 / 80.0;
                Vector::new(r * a.cos(), r * a.sin(), z)
            })
        };
        ring(0.0401, 0.0).chain(ring(0.043, 0.0027)).chain(ring(0.043, 0.12)).collect()
    }

    #[test]
    fn a_collision_hull_drops_vertices_within_the_tolerance_and_stands_level() {
        let pts = fine_can();
        let hull = collision_hull(&pts).unwrap();
        let poly = hull.as_convex_polyhedron().unwrap();
        assert!(poly.points().len() < pts.len() / 2, "{} of {} vertices kept", poly.points().len(), pts.len());
        // resting_hull sinks face vertices by up to 1 mm more; the planes bound both.
        let planes = face_planes(poly.points()).unwrap();
        for p in &pts {
            let off = planes.iter().map(|(n, d)| n.dot(*p) - d).fold(f32::MIN, f32::max);
            assert!(off <= HULL_TOLERANCE + 1e-3 + 1e-6, "{p:?} is {off} m outside");
        }
        // It stands on a level face wide enough to hold it up: the foot's quad spans the base.
        let base = poly.faces().iter().find(|f| f.normal.z < -0.9999).expect("a level base");
        let adj = poly.vertices_adj_to_face();
        let first = base.first_vertex_or_edge as usize;
        let quad: Vec<Vector> = adj[first..first + base.num_vertices_or_edges as usize]
            .iter()
            .map(|&v| poly.points()[v as usize])
            .collect();
        let centre = quad.iter().copied().sum::<Vector>() / quad.len() as f32;
        assert!(centre.truncate().length() < 0.01, "the base quad is off centre: {quad:?}");
        assert!(quad.iter().all(|p| p.truncate().length() > 0.03), "{quad:?}");
    }
}
