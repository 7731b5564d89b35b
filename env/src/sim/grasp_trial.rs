//! One grasp trial: plan, check, approach, close, lift, (shake), judge. Each trial restores a
//! snapshot of the scene + gripper world instead of rebuilding it.

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;
use rayon::prelude::*;

use super::planner_noise::{CollisionScene, GripperShape, path_length, plan_rrt_connect, tracking_error};
use super::{FailureReason, Grasp, GraspConfig, Outcome, SceneWorld, SimError};
use crate::gripper::{GripperModel, JointKind};
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion, Vector3, from_glam_pose, to_glam_pose};
use crate::scene::Scene;

/// Marks a collider's `user_data` as a gripper link (the low bits hold the link index).
const GRIPPER_TAG: u128 = 1 << 100;
/// Where the gripper waits in the snapshot, m above the table: far from everything.
const PARK_HEIGHT: Real = 10.0;
/// Motor position error at which the force limit is reached: 3.5 cm or 0.3 rad (the peers'
/// kp = 2000 N/m at 70 N). Stiffer servos slam the fingers in and sink them into the object.
const SATURATION: [Real; 2] = [0.035, 0.3];
/// Lightest finger body, kg: at the contact stiffness of `WorldParams` (120 Hz, scaled by the
/// effective mass) a 10 g finger pushed at 70 N sinks centimetres into the object and lets go.
const MIN_LINK_MASS: f32 = 0.05;
/// Motor damping over stiffness, s (the peers' kd/kp). Much more damping makes rapier's
/// ForceBased motor a soft constraint that squeezes with a few newtons instead of the cap.
const DAMPING_RATIO: Real = 0.01;
/// Steps between checks, during the lift, that the target is still between the fingers.
const LET_GO_CHECK: usize = 12;
/// Opening speed, m/s, below which the squeezing fingers stand still.
const STALL_SPEED: Real = 0.002;
/// Steps the fingers must stand still to end the squeeze early (50 ms at 240 Hz).
const STALL_STEPS: usize = 12;
/// Approach steps simulated before the gripper can first touch anything, at the most: its
/// travel in this many steps is the gap at which a trial's physics starts (1.25 mm at VGN's
/// 0.1 m/s and 240 Hz). Starting at rapier's 3 mm prediction distance instead simulated 5%
/// more steps (253.8 against 240.9 a trial) for the same labels: 96.5% of 200 stayed, where
/// re-seeding keeps 88-90.5%.
const APPROACH_LEAD: Real = 3.0;
/// Longest wait for the scene's objects to fall asleep before the snapshot, s.
const SLEEP_WAIT: Real = 4.0;
/// Gap, m, at or below which a pair of colliders touches. rapier reports every contact within
/// its prediction distance as active (3 mm here, up to 2 cm for fast pairs, 2 cm in rapier's
/// own default), and counting those as touches aborted approaches 2 cm above the table and
/// kept targets that had left a finger; 1 mm covers the staleness of a recycled contact
/// (`WorldParams::contact_recycle_distance`).
const TOUCH_DISTANCE: f32 = 0.001;

/// Every part of a rapier world that carries state; the pipelines are workspaces and start fresh.
#[derive(Clone)]
struct WorldSnapshot {
    gravity: Vector,
    integration_parameters: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
}

impl WorldSnapshot {
    fn capture(w: &PhysicsWorld) -> WorldSnapshot {
        WorldSnapshot {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
        }
    }

    fn restore(&self) -> PhysicsWorld {
        let s = self.clone();
        PhysicsWorld {
            gravity: s.gravity,
            integration_parameters: s.integration_parameters,
            islands: s.islands,
            broad_phase: s.broad_phase,
            narrow_phase: s.narrow_phase,
            bodies: s.bodies,
            colliders: s.colliders,
            impulse_joints: s.impulse_joints,
            multibody_joints: s.multibody_joints,
            ..PhysicsWorld::default()
        }
    }
}

/// A scene and a gripper in one rapier world, built once; [`GraspWorld::run`] restores it for
/// every trial, so trials are independent of each other and of the thread they run on.
///
/// # Example
/// ```no_run
/// # use r2s2r_env::prelude::*;
/// # use r2s2r_env::sim::{Grasp, GraspConfig, GraspWorld};
/// # fn demo(scene: &Scene, gripper: &r2s2r_env::gripper::GripperModel, grasp: Grasp) {
/// let world = GraspWorld::new(scene, gripper, &GraspConfig::default()).unwrap();
/// let outcome = world.run(&grasp, 0, 7).unwrap();
/// println!("{:?}", outcome.failure_reason);
/// # }
/// ```
pub struct GraspWorld {
    scene: Arc<Scene>,
    gripper: Arc<GripperModel>,
    config: GraspConfig,
    snapshot: WorldSnapshot,
    table: ColliderHandle,
    object_bodies: Vec<RigidBodyHandle>,
    object_colliders: Vec<ColliderHandle>,
    /// Object poses in the snapshot, after the wait for sleep: what neighbours are judged against.
    rest_poses: Vec<Isometry3>,
    /// Every object sleeps in the snapshot, so nothing moves unless the gripper touches it.
    settled: bool,
    link_bodies: Vec<RigidBodyHandle>,
    joints: Vec<ImpulseJointHandle>,
    /// Which finger (0 or 1) each link belongs to, if any.
    side: Vec<Option<usize>>,
    collision: CollisionScene,
}

impl GraspWorld {
    /// Builds the scene's world, adds the gripper parked far above it, and captures the state.
    /// The world owns (cheap, shared) copies of both, so it can live in a Python object.
    pub fn new(scene: &Scene, gripper: &GripperModel, config: &GraspConfig) -> Result<GraspWorld, SimError> {
        config.validate()?;
        let mut sw = SceneWorld::build(scene, &config.world)?;
        // Let the resting objects fall asleep before the gripper joins (stepping
        // it would leave its joints' impulses in the snapshot), so a trial simulates only
        // what the gripper touches (contact wakes a body). rapier sleeps a body after 2 s at
        // rest; objects that never settle stay awake and are simulated as before.
        let settled = sw.step_until_asleep((SLEEP_WAIT / config.world.dt as Real) as usize);
        let SceneWorld { mut world, table, bodies: object_bodies, colliders: object_colliders } = sw;
        let rest_poses = object_bodies.iter().map(|h| from_glam_pose(world.bodies[*h].position())).collect();
        let park = Isometry3::translation(0.0, 0.0, PARK_HEIGHT);
        let q_open = gripper.manifest.open_value;
        let poses = gripper.link_poses(q_open);
        let group = InteractionGroups::new(Group::GROUP_2, Group::ALL ^ Group::GROUP_2, InteractionTestMode::And);
        let mut link_bodies = Vec::with_capacity(gripper.links.len());
        for (k, link) in gripper.links.iter().enumerate() {
            let builder = if k == 0 {
                RigidBodyBuilder::kinematic_position_based()
            } else {
                let mp = link.mass_properties;
                let scale = (MIN_LINK_MASS / mp.mass().max(1e-9)).max(1.0);
                let mp = MassProperties::with_principal_inertia_frame(
                    mp.local_com,
                    mp.mass() * scale,
                    mp.principal_inertia() * scale,
                    mp.principal_inertia_local_frame,
                );
                config.world.dynamic_body().additional_mass_properties(mp)
            };
            let body = world.insert_body(builder.pose(to_glam_pose(&(park * poses[k]))));
            for (at, shape) in &link.shapes {
                world.insert_collider(
                    ColliderBuilder::new(shape.clone())
                        .position(to_glam_pose(at))
                        .density(0.0)
                        .friction(config.gripper_friction as f32)
                        .collision_groups(group)
                        .user_data(GRIPPER_TAG | k as u128),
                    Some(body),
                );
            }
            link_bodies.push(body);
        }
        let mut joints = Vec::with_capacity(gripper.joints.len());
        for j in &gripper.joints {
            let x_to_axis = UnitQuaternion::rotation_between(&Vector3::x(), &j.axis)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
            // A prismatic joint's anchor may sit anywhere on the child: put it at the centre of
            // mass, so that pad forces do not lever the angular locks (a finger anchored at its
            // root tilts under 70 N and touches with one edge).
            let anchor = match j.kind {
                JointKind::Prismatic => {
                    let c = gripper.links[j.child].mass_properties.local_com;
                    Translation3::new(c.x as Real, c.y as Real, c.z as Real)
                }
                JointKind::Revolute => Translation3::identity(),
            };
            let f2 = Isometry3::from_parts(anchor, x_to_axis);
            let (mask, axis) = match j.kind {
                JointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
                JointKind::Revolute => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
            };
            let (stiffness, damping) = gains(j);
            let cap = j.motor_cap;
            let q0 = gripper.joint_value(j, q_open);
            let data = GenericJointBuilder::new(mask)
                .local_frame1(to_glam_pose(&(j.origin * f2)))
                .local_frame2(to_glam_pose(&f2))
                .limits(axis, [j.limits[0] as f32, j.limits[1] as f32])
                .motor_model(axis, MotorModel::ForceBased)
                .motor_max_force(axis, cap as f32)
                .motor_position(axis, q0 as f32, stiffness as f32, damping as f32)
                .contacts_enabled(false)
                .build();
            joints.push(world.insert_impulse_joint(link_bodies[j.parent], link_bodies[j.child], data));
        }
        let mut side = vec![None; gripper.links.len()];
        for (s, &f) in gripper.fingers.iter().enumerate() {
            let mut link = f;
            while link != 0 {
                side[link] = Some(s);
                link = gripper.joints.iter().find(|j| j.child == link).map_or(0, |j| j.parent);
            }
        }
        let mut statics: Vec<(Isometry3, SharedShape)> = Vec::new();
        for &h in std::iter::once(&table).chain(&object_colliders) {
            let c = &world.colliders[h];
            statics.push((from_glam_pose(c.position()), c.shared_shape().clone()));
        }
        Ok(GraspWorld {
            scene: Arc::new(scene.clone()),
            gripper: Arc::new(gripper.clone()),
            config: config.clone(),
            snapshot: WorldSnapshot::capture(&world),
            rest_poses,
            settled,
            table,
            object_bodies,
            object_colliders,
            link_bodies,
            joints,
            side,
            collision: CollisionScene::new(statics),
        })
    }

    /// The scene this world was built from.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The gripper in this world.
    pub fn gripper(&self) -> &GripperModel {
        &self.gripper
    }

    /// The trial settings this world was built with.
    pub fn config(&self) -> &GraspConfig {
        &self.config
    }

    /// Runs one trial on object `target` with the planner and tracking noise seeded by `seed`.
    pub fn run(&self, grasp: &Grasp, target: usize, seed: u64) -> Result<Outcome, SimError> {
        let (g, cfg) = (&*self.gripper, &self.config);
        self.check_grasp(grasp, target)?;
        let q_pre = self.pre_shape(grasp);
        let open_shape = self.shape_at(q_pre);
        let pregrasp = back(&grasp.pose, cfg.pregrasp_distance);
        let mut out = Outcome {
            is_success: false,
            failure_reason: None,
            width: 0.0,
            target_height: 0.0,
            max_neighbour_tilt: 0.0,
            max_neighbour_shift: 0.0,
            executed_pose: grasp.pose,
            path_length: 0.0,
            steps: 0,
        };
        let fail = |mut o: Outcome, r: FailureReason| {
            o.failure_reason = Some(r);
            Ok(o)
        };
        let blocked = if cfg.allow_contact {
            open_shape.hits(&self.collision, &pregrasp)
        } else {
            self.open_hits(&open_shape, grasp)
        };
        if blocked {
            return fail(out, FailureReason::CollisionOnApproach);
        }

        // Zero noise must give the same trial for every seed, so the planner's stream ignores it.
        let p = &cfg.planner;
        let noisy = p.noise_scale > 0.0;
        let mut rng = ChaCha8Rng::seed_from_u64(if noisy { seed } else { 0 });
        let start = Isometry3::from_parts(Translation3::new(0.0, 0.0, p.start_height), pregrasp.rotation);
        let [hx, hy] = self.scene.table.half_extents;
        let bounds = (Vector3::new(-hx, -hy, 0.0), Vector3::new(hx, hy, p.start_height + 0.2));
        let is_free = |pose: &Isometry3| !open_shape.hits(&self.collision, pose);
        let Some(path) = plan_rrt_connect(&start, &pregrasp, &is_free, bounds, p, &mut rng) else {
            return fail(out, FailureReason::PlanningFailure);
        };
        out.path_length = path_length(&path, p.rotation_weight);
        let executed = if noisy {
            let (dp, dr) = tracking_error(out.path_length, p, &mut rng);
            Isometry3::from_parts(Translation3::from(dp), UnitQuaternion::new(dr)) * grasp.pose
        } else {
            grasp.pose
        };
        out.executed_pose = executed;

        let mut world = self.snapshot.restore();
        // The target is about to be squeezed: simulate it from the start rather than rely on a
        // contact to wake it (linkage fingers can press a sleeping body without waking it).
        world.bodies[self.object_bodies[target]].wake_up(true);
        let dt = cfg.world.dt as Real;
        let steps = |t: Real| ((t / dt).round() as usize).max(1);

        // Approach: contact with the table aborts (VGN); touching objects is left to the physics.
        // In a settled scene nothing pushes the gripper until a gap to it closes within a step
        // (a speculative contact only stops what would otherwise cross it), so the physics
        // would only carry the gripper through empty space: the trial starts at the last
        // approach step before it comes within APPROACH_LEAD steps' travel of a shape, or at
        // the grasp pose when the whole approach is free.
        let approach = executed.rotation * Vector3::z() * cfg.pregrasp_distance;
        let pregrasp_executed = back(&executed, cfg.pregrasp_distance);
        let margin = (APPROACH_LEAD * cfg.approach_speed * dt).min(cfg.world.contact_prediction_distance as Real);
        let free = if cfg.skip_free_approach && self.settled {
            open_shape.free_fraction(&self.collision, &pregrasp_executed, &approach, margin)
        } else {
            0.0
        };
        let n = steps(cfg.pregrasp_distance / cfg.approach_speed);
        let at = |k: usize| back(&executed, cfg.pregrasp_distance * (1.0 - k as Real / n as Real));
        if free >= 1.0 {
            self.place_gripper(&mut world, &executed, q_pre);
        } else {
            let first = (free * n as Real).floor() as usize;
            self.place_gripper(&mut world, &at(first), q_pre);
            for k in first + 1..=n {
                self.step(&mut world, &at(k), q_pre, 0.0);
                out.steps += 1;
                if self.touches_table(&world) {
                    return fail(out, FailureReason::CollisionOnApproach);
                }
            }
        }
        // Close: ramp the drive shut over the first half, then let the motors squeeze until the
        // fingers have stood still for a while (or the time is up).
        let q_closed = g.manifest.closed_value;
        let n = steps(cfg.close_time);
        let (mut width, mut still) = (Real::NAN, 0);
        for k in 1..=n {
            let s = (2.0 * k as Real / n as Real).min(1.0);
            let rate = if s < 1.0 { (q_closed - q_pre) / (0.5 * cfg.close_time) } else { 0.0 };
            self.step(&mut world, &executed, q_pre + (q_closed - q_pre) * s, rate);
            out.steps += 1;
            if s == 1.0 {
                let now = g.width_for_drive(self.drive_value(&world));
                still = if (now - width).abs() < STALL_SPEED * dt { still + 1 } else { 0 };
                width = now;
                if still == STALL_STEPS {
                    break;
                }
            }
        }
        out.width = g.width_for_drive(self.drive_value(&world));
        let target_col = self.object_colliders[target];
        if self.touch_sides(&world, target_col) != [true, true] {
            out.target_height = self.lowest_point(&world, target);
            return fail(out, FailureReason::Empty);
        }
        // Lift along world z, then shake.
        let lifted = |dz: Real| Translation3::new(0.0, 0.0, dz) * executed;
        let n = steps(cfg.lift_time);
        let mut let_go = false;
        for k in 1..=n {
            self.step(&mut world, &lifted(cfg.lift_height * k as Real / n as Real), q_closed, 0.0);
            out.steps += 1;
            if k % LET_GO_CHECK == 0 && self.touch_sides(&world, target_col) != [true, true] {
                // Out of the fingers mid-lift, the target only falls: a slip, known already.
                let_go = true;
                break;
            }
        }
        if cfg.shake_cycles > 0 && !let_go {
            let top = lifted(cfg.lift_height);
            let y = top.rotation * Vector3::y();
            for dir in [Vector3::z(), y] {
                let n = steps(cfg.shake_cycles as Real / cfg.shake_frequency);
                for k in 1..=n {
                    let phase = std::f64::consts::TAU * cfg.shake_cycles as Real * k as Real / n as Real;
                    let off = dir * cfg.shake_amplitude * phase.sin();
                    self.step(&mut world, &(Translation3::from(off) * top), q_closed, 0.0);
                    out.steps += 1;
                }
            }
        }
        out.target_height = self.lowest_point(&world, target);
        for (i, rest) in self.rest_poses.iter().enumerate().filter(|(i, _)| *i != target) {
            let now = from_glam_pose(world.bodies[self.object_bodies[i]].position());
            let tilt = tilt_between(&rest.rotation, &now.rotation);
            out.max_neighbour_tilt = out.max_neighbour_tilt.max(tilt);
            out.max_neighbour_shift =
                out.max_neighbour_shift.max((now.translation.vector - rest.translation.vector).norm());
        }
        let held = out.target_height > cfg.hold_height && self.touch_sides(&world, target_col) == [true, true];
        if !held {
            return fail(out, FailureReason::Slip);
        }
        if out.max_neighbour_tilt > cfg.max_neighbour_tilt || out.max_neighbour_shift > cfg.max_neighbour_shift {
            return fail(out, FailureReason::NeighbourDisturbed);
        }
        out.is_success = true;
        Ok(out)
    }

    /// Whether the gripper, pre-shaped for `grasp`, intersects the table or an object at the
    /// grasp pose or at the pre-grasp pose: the collision pre-filter of candidate sampling, and
    /// the first test of every trial. Exact (parry), and much cheaper than a trial.
    pub fn collides(&self, grasp: &Grasp) -> bool {
        self.open_hits(&self.shape_at(self.pre_shape(grasp)), grasp)
    }

    fn open_hits(&self, open_shape: &GripperShape, grasp: &Grasp) -> bool {
        let pregrasp = back(&grasp.pose, self.config.pregrasp_distance);
        open_shape.hits(&self.collision, &grasp.pose) || open_shape.hits(&self.collision, &pregrasp)
    }

    /// The drive value the gripper opens to before a grasp: its width plus the margin.
    fn pre_shape(&self, grasp: &Grasp) -> Real {
        pre_shape(&self.gripper, &self.config, grasp)
    }

    /// The gripper's collision shapes in the grasp frame at drive value `q`.
    fn shape_at(&self, q: Real) -> GripperShape {
        gripper_shape(&self.gripper, q)
    }

    fn check_grasp(&self, grasp: &Grasp, target: usize) -> Result<(), SimError> {
        let bad = |field, value: String, reason: &str| {
            Err(SimError::BadGrasp { index: 0, field, value, reason: reason.into() })
        };
        if target >= self.scene.objects.len() {
            return bad("target", target.to_string(), &format!("the scene has {} objects", self.scene.objects.len()));
        }
        let h = grasp.pose.to_homogeneous();
        if h.iter().any(|x| !x.is_finite()) {
            return bad("pose", format!("{h}"), "must be finite");
        }
        if !(grasp.width.is_finite() && (0.0..=self.gripper.manifest.max_width + 1e-9).contains(&grasp.width)) {
            return bad("width", grasp.width.to_string(), &format!("must be 0-{} m", self.gripper.manifest.max_width));
        }
        Ok(())
    }

    fn place_gripper(&self, world: &mut PhysicsWorld, tcp: &Isometry3, q: Real) {
        for (pose, &h) in self.gripper.link_poses(q).iter().zip(&self.link_bodies) {
            let b = &mut world.bodies[h];
            let p = to_glam_pose(&(tcp * pose));
            b.set_position(p, true);
            if b.is_kinematic() {
                b.set_next_kinematic_position(p);
            }
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(Vector::ZERO, true);
        }
        self.set_targets(world, q, 0.0);
    }

    /// Sets every joint's motor to its coupled target `q` (drive value) moving at `dq` per s.
    fn set_targets(&self, world: &mut PhysicsWorld, q: Real, dq: Real) {
        for (j, &h) in self.gripper.joints.iter().zip(&self.joints) {
            let axis = if j.kind == JointKind::Prismatic { JointAxis::LinX } else { JointAxis::AngX };
            let (k, c) = gains(j);
            if let Some(joint) = world.impulse_joints.get_mut(h, false) {
                let target = self.gripper.joint_value(j, q) as f32;
                joint.data.set_motor(axis, target, (j.coupling.0 * dq) as f32, k as f32, c as f32);
            }
        }
    }

    fn step(&self, world: &mut PhysicsWorld, tcp: &Isometry3, q: Real, dq: Real) {
        let palm = tcp * self.gripper.tcp.inverse();
        world.bodies[self.link_bodies[0]].set_next_kinematic_position(to_glam_pose(&palm));
        self.set_targets(world, q, dq);
        world.step();
    }

    fn drive_value(&self, world: &PhysicsWorld) -> Real {
        let j = &self.gripper.joints[self.gripper.drive];
        let parent = from_glam_pose(world.bodies[self.link_bodies[j.parent]].position());
        let child = from_glam_pose(world.bodies[self.link_bodies[j.child]].position());
        let rel = (parent * j.origin).inverse() * child;
        match j.kind {
            JointKind::Prismatic => rel.translation.vector.dot(&j.axis),
            JointKind::Revolute => {
                let (axis, angle) = rel.rotation.axis_angle().unwrap_or((j.axis, 0.0));
                angle * axis.dot(&j.axis).signum()
            }
        }
    }

    fn touches_table(&self, world: &PhysicsWorld) -> bool {
        world.contact_pairs_with(self.table).any(|p| {
            touches(p) && {
                let other = if p.collider1 == self.table { p.collider2 } else { p.collider1 };
                world.colliders.get(other).is_some_and(|c| c.user_data & GRIPPER_TAG != 0)
            }
        })
    }

    fn touch_sides(&self, world: &PhysicsWorld, target: ColliderHandle) -> [bool; 2] {
        let mut sides = [false; 2];
        for p in world.contact_pairs_with(target).filter(|p| touches(p)) {
            let other = if p.collider1 == target { p.collider2 } else { p.collider1 };
            let Some(c) = world.colliders.get(other) else { continue };
            if c.user_data & GRIPPER_TAG != 0
                && let Some(s) = self.side[(c.user_data & 0xffff) as usize]
            {
                sides[s] = true;
            }
        }
        sides
    }

    fn lowest_point(&self, world: &PhysicsWorld, target: usize) -> Real {
        world.colliders[self.object_colliders[target]].compute_aabb().mins.z as Real
    }
}

/// Whether a contact pair has a point within [`TOUCH_DISTANCE`].
fn touches(pair: &ContactPair) -> bool {
    pair.manifolds().iter().any(|m| m.points.iter().any(|c| c.dist <= TOUCH_DISTANCE))
}

/// The drive value `g` opens to before `grasp`: its width plus the configured margin.
pub(crate) fn pre_shape(g: &GripperModel, config: &GraspConfig, grasp: &Grasp) -> Real {
    g.drive_for_width((grasp.width + config.width_margin).min(g.manifest.max_width))
}

/// The collision shapes of `g` in its grasp frame at drive value `q`.
pub(crate) fn gripper_shape(g: &GripperModel, q: Real) -> GripperShape {
    let mut v = Vec::new();
    for (link, pose) in g.links.iter().zip(&g.link_poses(q)) {
        v.extend(link.shapes.iter().map(|(at, s)| (pose * at, s.clone())));
    }
    GripperShape::new(v)
}

/// `pose` moved back by `d` along its approach (grasp z).
pub(crate) fn back(pose: &Isometry3, d: Real) -> Isometry3 {
    pose * Translation3::new(0.0, 0.0, -d)
}

/// Motor stiffness and damping of joint `j`: the force limit is reached at a position error of
/// [`SATURATION`], damped by [`DAMPING_RATIO`].
fn gains(j: &crate::gripper::GripperJoint) -> (Real, Real) {
    let k = j.motor_cap / SATURATION[(j.kind == JointKind::Revolute) as usize];
    (k, k * DAMPING_RATIO)
}

fn tilt_between(a: &UnitQuaternion, b: &UnitQuaternion) -> Real {
    let (za, zb) = (a * Vector3::z(), b * Vector3::z());
    za.dot(&zb).clamp(-1.0, 1.0).acos()
}

/// Runs one grasp trial: plan to the pre-grasp pose, check for collisions, approach, close with
/// force-limited motors, lift and judge. The same `seed` gives the same outcome, bit for bit.
pub fn simulate_grasp(
    scene: &Scene,
    gripper: &GripperModel,
    grasp: &Grasp,
    target_object: usize,
    seed: u64,
    config: &GraspConfig,
) -> Result<Outcome, SimError> {
    GraspWorld::new(scene, gripper, config)?.run(grasp, target_object, seed)
}

/// Runs many `(grasp, target, seed)` trials on one scene in parallel (rayon), one restored
/// world per trial; the outcomes do not depend on the number of threads.
pub fn simulate_grasps(
    scene: &Scene,
    gripper: &GripperModel,
    config: &GraspConfig,
    tasks: &[(Grasp, usize, u64)],
) -> Result<Vec<Outcome>, SimError> {
    let world = GraspWorld::new(scene, gripper, config)?;
    tasks
        .par_iter()
        .enumerate()
        .map(|(i, (g, t, s))| {
            world.run(g, *t, *s).map_err(|e| match e {
                SimError::BadGrasp { field, value, reason, .. } => {
                    SimError::BadGrasp { index: i, field, value, reason }
                }
                other => other,
            })
        })
        .collect()
}
