//! The standard can-grasp trial of `shared/bench/peers` (`grasp_spec.py`) in rapier, timed the
//! same way and reported as the same JSON line, so that it sits beside PyBullet, MuJoCo and
//! SAPIEN in `run_all.sh`.

use std::time::Instant;

use rapier3d::prelude::*;
use serde_json::{Value, json};

use super::WorldParams;

const DT: f32 = 1.0 / 240.0;
const FRICTION: f32 = 0.8;
const CAN_R: f32 = 0.033;
const CAN_H: f32 = 0.12;
const CAN_MASS: f32 = 0.35;
const PALM_HALF: [f32; 3] = [0.01, 0.10, 0.02];
const FINGER_HALF: [f32; 3] = [0.01, 0.005, 0.025];
const FINGER_MASS: f32 = 0.05;
const MAX_OPENING: f32 = 0.08;
const TRAVEL: f32 = MAX_OPENING / 2.0;
const FINGER_Z: f32 = -(PALM_HALF[2] + FINGER_HALF[2]);
const TIP_Z: f32 = -(PALM_HALF[2] + 2.0 * FINGER_HALF[2]);
const GRIP_FORCE: f32 = 40.0;
const KP: f32 = 2000.0;
const KD: f32 = 20.0;
const TIP_START_Z: f32 = CAN_H / 2.0 + 0.10;
const TIP_GRASP_Z: f32 = CAN_H - 0.03;
const LIFT: f32 = 0.20;
const N_APPROACH: usize = 120;
const N_CLOSE: usize = 120;
const N_LIFT: usize = 240;
const N_STEPS: usize = N_APPROACH + N_CLOSE + N_LIFT;
const PALM_START_Z: f32 = TIP_START_Z - TIP_Z;
const PALM_GRASP_Z: f32 = TIP_GRASP_Z - TIP_Z;
const RING_RADIUS: f32 = 0.12;
const TILT_LIMIT_DEG: f64 = 15.0;
/// Sides of the polygonal prisms standing in for cylinders (see `resting_hull`).
const CYLINDER_SIDES: usize = 32;

/// Which trial of the spec to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CanGraspVariant {
    /// The can alone.
    Single,
    /// The can and 8 neighbours on a ring.
    Clutter,
    /// Both, in that order.
    Both,
}

impl std::str::FromStr for CanGraspVariant {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "single" => Ok(CanGraspVariant::Single),
            "clutter" => Ok(CanGraspVariant::Clutter),
            "both" => Ok(CanGraspVariant::Both),
            other => Err(format!("variant: unknown value {other:?} (expected single, clutter or both)")),
        }
    }
}

/// `grasp_spec.schedule()`: palm target z and finger target d at the end of step k.
fn schedule(k: usize) -> (f32, f32) {
    let t = (k + 1) as f32 * DT;
    let (ta, tc) = (N_APPROACH as f32 * DT, N_CLOSE as f32 * DT);
    if k < N_APPROACH {
        (PALM_START_Z + (PALM_GRASP_Z - PALM_START_Z) / ta * t, TRAVEL)
    } else if k < N_APPROACH + N_CLOSE {
        (PALM_GRASP_Z, TRAVEL * (1.0 - (t - ta) / 0.25).max(0.0))
    } else {
        (PALM_GRASP_Z + LIFT / (2.0 * N_LIFT as f32 * DT / 2.0) * (t - ta - tc), 0.0)
    }
}

fn prism(r: f32, h: f32) -> SharedShape {
    let mut pts = Vec::with_capacity(2 * CYLINDER_SIDES);
    for k in 0..CYLINDER_SIDES {
        let a = std::f32::consts::TAU * k as f32 / CYLINDER_SIDES as f32;
        for z in [-h / 2.0, h / 2.0] {
            pts.push(Vector::new(r * a.cos(), r * a.sin(), z));
        }
    }
    super::resting_hull(&pts).expect("a prism has volume")
}

struct Trial {
    snapshot: (IslandManager, BroadPhaseBvh, NarrowPhase, RigidBodySet, ColliderSet, ImpulseJointSet),
    world: PhysicsWorld,
    palm: RigidBodyHandle,
    fingers: [RigidBodyHandle; 2],
    joints: [ImpulseJointHandle; 2],
    can: RigidBodyHandle,
    neighbours: Vec<RigidBodyHandle>,
}

impl Trial {
    fn build(clutter: bool, sleeping: bool) -> Trial {
        let params = WorldParams::default();
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::new(0.0, 0.0, -9.81);
        params.apply(&mut w.integration_parameters);
        w.integration_parameters.dt = DT;
        let table = w.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.025)));
        w.insert_collider(ColliderBuilder::cuboid(0.5, 0.5, 0.025).friction(FRICTION), Some(table));
        // Dropped from 0.1 mm: an exactly touching start can get a wrong first normal.
        let can = w.insert_body(params.dynamic_body().translation(Vector::new(0.0, 0.0, CAN_H / 2.0 + 1e-4)));
        w.insert_collider(ColliderBuilder::new(prism(CAN_R, CAN_H)).mass(CAN_MASS).friction(FRICTION), Some(can));
        let mut neighbours = Vec::new();
        if clutter {
            for k in 0..8 {
                let a = (22.5f32 + 45.0 * k as f32).to_radians();
                let (x, y) = (RING_RADIUS * a.cos(), RING_RADIUS * a.sin());
                let (shape, hz, yaw, mass) = if k % 2 == 0 {
                    let (r, h) = if k % 4 == 0 { (0.025, 0.10) } else { (0.02, 0.08) };
                    (prism(r, h), h / 2.0, 0.0, 0.2)
                } else {
                    let [hx, hy, hz] = if k % 4 == 1 { [0.02, 0.02, 0.04] } else { [0.025, 0.015, 0.05] };
                    (SharedShape::cuboid(hx, hy, hz), hz, a, 0.15)
                };
                let b = w.insert_body(
                    params
                        .dynamic_body()
                        .translation(Vector::new(x, y, hz + 1e-4))
                        .rotation(Vector::new(0.0, 0.0, yaw)),
                );
                w.insert_collider(ColliderBuilder::new(shape).mass(mass).friction(FRICTION), Some(b));
                neighbours.push(b);
            }
        }
        let palm = w.insert_body(RigidBodyBuilder::kinematic_position_based().translation(Vector::new(
            0.0,
            0.0,
            PALM_START_Z,
        )));
        w.insert_collider(
            ColliderBuilder::cuboid(PALM_HALF[0], PALM_HALF[1], PALM_HALF[2]).friction(FRICTION),
            Some(palm),
        );
        let mut fingers = [palm; 2];
        let mut joints = [ImpulseJointHandle::invalid(); 2];
        for (s, sign) in [1.0f32, -1.0].into_iter().enumerate() {
            let y = sign * (TRAVEL + FINGER_HALF[1]);
            let f = w.insert_body(params.dynamic_body().translation(Vector::new(0.0, y, PALM_START_Z + FINGER_Z)));
            w.insert_collider(
                ColliderBuilder::cuboid(FINGER_HALF[0], FINGER_HALF[1], FINGER_HALF[2])
                    .mass(FINGER_MASS)
                    .friction(FRICTION),
                Some(f),
            );
            // Joint coordinate d = inner-face offset from the palm's mid-plane.
            let joint = PrismaticJointBuilder::new(Vector::new(0.0, sign, 0.0))
                .local_anchor1(Vector::new(0.0, sign * FINGER_HALF[1], FINGER_Z))
                .local_anchor2(Vector::ZERO)
                .limits([0.0, TRAVEL])
                .motor_model(MotorModel::ForceBased)
                .motor_max_force(GRIP_FORCE)
                .motor_position(TRAVEL, KP, KD)
                .contacts_enabled(false);
            joints[s] = w.insert_impulse_joint(palm, f, joint);
            fingers[s] = f;
        }
        // With sleeping on, let the resting neighbours fall asleep before the snapshot (rapier
        // puts a body to sleep after 2 s at rest), as PhysX does during SAPIEN's trial. A body
        // built asleep 0.1 mm above the table misbehaves when woken, so they settle first.
        if sleeping && clutter {
            for _ in 0..(6.0 / DT) as usize {
                w.step();
                if neighbours.iter().all(|h| w.bodies[*h].is_sleeping()) {
                    break;
                }
            }
        }
        let snapshot = (
            w.islands.clone(),
            w.broad_phase.clone(),
            w.narrow_phase.clone(),
            w.bodies.clone(),
            w.colliders.clone(),
            w.impulse_joints.clone(),
        );
        Trial { snapshot, world: w, palm, fingers, joints, can, neighbours }
    }

    fn reset(&mut self) {
        let s = self.snapshot.clone();
        let w = &mut self.world;
        (w.islands, w.broad_phase, w.narrow_phase, w.bodies, w.colliders, w.impulse_joints) = s;
    }

    /// The 480 steps and the success test; returns the result and the ns spent in `step()`.
    fn run(&mut self) -> (Value, u128) {
        let mut step_ns = 0u128;
        let mut after_close = None;
        for k in 0..N_STEPS {
            let (z, d) = schedule(k);
            let w = &mut self.world;
            w.bodies[self.palm].set_next_kinematic_translation(Vector::new(0.0, 0.0, z));
            for j in self.joints {
                if let Some(j) = w.impulse_joints.get_mut(j, false) {
                    j.data.set_motor_position(JointAxis::LinX, d, KP, KD);
                }
            }
            let t0 = Instant::now();
            w.step();
            step_ns += t0.elapsed().as_nanos();
            if k + 1 == N_APPROACH + N_CLOSE {
                after_close = Some(self.can_in_palm());
            }
        }
        (self.evaluate(after_close.expect("close phase ran")), step_ns)
    }

    fn can_in_palm(&self) -> Vector {
        let b = &self.world.bodies;
        b[self.palm].position().inverse_transform_point(b[self.can].translation())
    }

    fn evaluate(&self, after_close: Vector) -> Value {
        let b = &self.world.bodies;
        let can = b[self.can].position();
        let a = can.rotation * Vector::Z;
        let az = a.z.abs() as f64;
        let lowest =
            can.translation.z as f64 - (CAN_H as f64 / 2.0 * az + CAN_R as f64 * (1.0 - az * az).max(0.0).sqrt());
        let p = self.can_in_palm();
        let palm = b[self.palm].position();
        let gap: f32 = self
            .fingers
            .iter()
            .map(|f| palm.inverse_transform_point(b[*f].translation()).y.abs() - FINGER_HALF[1])
            .sum();
        let between = p.y.abs() < gap / 2.0 + 1e-3
            && p.x.abs() < CAN_R
            && p.z + CAN_H / 2.0 > TIP_Z
            && p.z - CAN_H / 2.0 < FINGER_Z + FINGER_HALF[2]
            && gap > 0.1 * MAX_OPENING;
        let tilt = |v: Vector| (v.z / v.length()).clamp(-1.0, 1.0).acos().to_degrees() as f64;
        let max_tilt = self.neighbours.iter().map(|h| tilt(b[*h].rotation() * Vector::Z)).fold(0.0, f64::max);
        let ok = lowest > 0.10 && between && max_tilt <= TILT_LIMIT_DEG;
        let r = |x: f64, d: i32| (x * 10f64.powi(d)).round() / 10f64.powi(d);
        json!({
            "success": ok,
            "can_lowest_m": r(lowest, 5),
            "can_tilt_deg": r(tilt(a), 3),
            "can_in_palm_m": [r(p.x as f64, 5), r(p.y as f64, 5), r(p.z as f64, 5)],
            "gap_m": r(gap as f64, 5),
            "between_fingers": between,
            "max_neighbour_tilt_deg": r(max_tilt, 3),
            "slip_mm": r(((after_close.z - p.z) * 1000.0) as f64, 3),
        })
    }
}

fn cpu_time_s() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; the clock id is a constant.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn loadavg() -> Vec<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_default()
}

fn stats(xs: &[f64]) -> Value {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 };
    let r = |x: f64| (x * 1e4).round() / 1e4;
    json!({"median": r(median), "min": r(v[0]), "max": r(v[n - 1]), "mean": r(v.iter().sum::<f64>() / n as f64)})
}

/// Trials per second of `n` independent clutter trials on `threads` rayon threads, each thread
/// with its own world built before the clock starts (as a labelling worker would).
fn batch_rate(threads: usize, n: usize) -> f64 {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    pool.install(|| {
        let mut worlds: Vec<Trial> = (0..threads).into_par_iter().map(|_| Trial::build(true, true)).collect();
        let per = n.div_ceil(threads);
        let t0 = Instant::now();
        let ok: usize = worlds
            .par_iter_mut()
            .map(|t| {
                (0..per)
                    .filter(|_| {
                        t.reset();
                        t.run().0["success"] == json!(true)
                    })
                    .count()
            })
            .sum();
        assert!(ok <= per * threads);
        (per * threads) as f64 / t0.elapsed().as_secs_f64()
    })
}

/// Runs the standard trial (`--trials`, `--warmup` as the peers) and returns the JSON line the
/// peers print, plus a `batch` entry (clutter trials per second on 1 and 2 rayon threads).
pub fn can_grasp_trial_bench(variant: CanGraspVariant, trials: usize, warmup: usize, label: &str) -> Vec<String> {
    let trials = trials.max(1);
    let variants: &[(&str, bool)] = match variant {
        CanGraspVariant::Single => &[("single", false)],
        CanGraspVariant::Clutter => &[("clutter", true)],
        CanGraspVariant::Both => &[("single", false), ("clutter", true)],
    };
    let load_start = loadavg();
    let mut out = serde_json::Map::new();
    for &(name, clutter) in variants {
        let t0 = Instant::now();
        let mut trial = Trial::build(clutter, true);
        let build_ms = t0.elapsed().as_secs_f64() * 1e3;
        for _ in 0..warmup {
            trial.reset();
            trial.run();
        }
        let (mut wall, mut cpu, mut step, mut reset, mut results) = (vec![], vec![], vec![], vec![], vec![]);
        for _ in 0..trials {
            let t0 = Instant::now();
            trial.reset();
            let (c1, t1) = (cpu_time_s(), Instant::now());
            let (res, ns) = trial.run();
            let (t2, c2) = (t1.elapsed().as_secs_f64(), cpu_time_s());
            reset.push((t1 - t0).as_secs_f64() * 1e3);
            wall.push(t2 * 1e3);
            cpu.push((c2 - c1) * 1e3);
            step.push(ns as f64 / 1e6);
            results.push(res);
        }
        let ok = results.iter().filter(|r| r["success"] == json!(true)).count();
        let tm = stats(&wall);
        let median = |xs: &[f64]| stats(xs)["median"].as_f64().unwrap_or(f64::NAN);
        let mut v = json!({
            "success": ok == results.len(),
            "successes": ok,
            "trials": results.len(),
            "trial_ms": tm,
            "steps_per_s": (N_STEPS as f64 / (median(&wall) / 1e3) * 10.0).round() / 10.0,
            "cpu_ms": stats(&cpu),
            "step_only_ms": stats(&step),
            "physics_steps_per_s": (N_STEPS as f64 / (median(&step) / 1e3) * 10.0).round() / 10.0,
            "reset_ms_median": (median(&reset) * 1e4).round() / 1e4,
            "build_ms": (build_ms * 100.0).round() / 100.0,
            "dynamic_bodies": if clutter { 11 } else { 3 },
            "last_trial": results.last().cloned().unwrap_or(Value::Null),
            "deterministic": results.iter().all(|r| *r == results[0]),
        });
        if clutter {
            let n = (4 * trials).max(8);
            let (one, two) = (batch_rate(1, n), batch_rate(2, n));
            v["batch"] = json!({"trials": n, "trials_per_s_1_thread": (one * 10.0).round() / 10.0,
                "trials_per_s_2_threads": (two * 10.0).round() / 10.0, "speedup": (two / one * 1000.0).round() / 1000.0});
        }
        out.insert(name.into(), v);
    }
    let line = json!({
        "sim": "rapier3d",
        "config": label,
        "version": "0.36",
        "steps_per_trial": N_STEPS,
        "sim_seconds_per_trial": N_STEPS as f64 * DT as f64,
        "friction": FRICTION,
        "settings": {
            "engine": "rapier3d 0.36 (Rust, f32), PhysicsWorld",
            "dt": DT,
            "solver_iterations": WorldParams::default().solver_iterations,
            "contact_natural_frequency": WorldParams::default().contact_frequency,
            "palm": "position-based kinematic body, set_next_kinematic_translation each step",
            "fingers": "impulse prismatic joints, ForceBased position motors kp 2000 N/m, kd 20 N s/m, max 40 N",
            "friction": "0.8 on every collider (average rule)",
            "shapes": "cuboids; cylinders as 32-gon prisms through resting_hull",
            "sleeping": "on: the built scene rests until the neighbours sleep (<= 6 s, in build_ms); contact wakes them",
            "threads": 1
        },
        "machine": {"cpu_count": std::thread::available_parallelism().map_or(1, |n| n.get()),
                    "python": null, "loadavg_start": load_start, "loadavg_end": loadavg()},
        "variants": out,
    });
    vec![line.to_string()]
}
