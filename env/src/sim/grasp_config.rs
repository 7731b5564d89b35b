use serde::{Deserialize, Serialize};

use super::{SimError, WorldParams};
use crate::math::Real;

/// The seeded planner and its noise (the paper's MPlib makes labels stochastic).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// Multiplies every noise term (default 1, range 0-10). 0 makes a trial deterministic and
    /// the same for every seed.
    pub noise_scale: Real,
    /// Tracking error at the grasp, standard deviation per axis, m (default 0.002, range 0-0.05).
    pub position_sigma: Real,
    /// Extra tracking error per metre of planned path, m/m (default 0.004, range 0-0.1).
    pub drift_per_metre: Real,
    /// Orientation tracking error, standard deviation per axis, rad (default 0.015, range 0-0.3).
    pub rotation_sigma: Real,
    /// Height of the start pose above the table, m (default 0.5, range 0.1-2).
    pub start_height: Real,
    /// RRT-Connect iterations before a planning failure (default 400, range 1-100000).
    pub max_iterations: usize,
    /// RRT extension step in the pose metric, m (default 0.05, range 0.005-0.5).
    pub step: Real,
    /// Metres per radian in the pose metric (default 0.1, range 0-1).
    pub rotation_weight: Real,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            noise_scale: 1.0,
            position_sigma: 0.002,
            drift_per_metre: 0.004,
            rotation_sigma: 0.015,
            start_height: 0.5,
            max_iterations: 400,
            step: 0.05,
            rotation_weight: 0.1,
        }
    }
}

/// Every knob of a grasp trial. The defaults follow VGN's protocol, 10 cm lift included (a
/// 20 cm lift at the same speed kept 95.5% of 200 labels, where re-seeding keeps 88%, and took
/// a third longer).
///
/// # Example
/// ```
/// # use r2s2r_env::sim::GraspConfig;
/// let cfg = GraspConfig { shake_cycles: 2, ..GraspConfig::default() };
/// cfg.validate().unwrap();
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspConfig {
    /// Physics settings (default: `WorldParams` with 240 Hz contacts, twice the settling
    /// stiffness, which keeps 70 N fingers within ~2 mm of the surface).
    #[serde(skip)]
    pub world: WorldParams,
    /// Pre-grasp offset back along −approach, m (default 0.05, VGN's; range 0-0.3).
    pub pregrasp_distance: Real,
    /// Approach speed from pre-grasp to grasp, m/s (default 0.1, VGN's; range 0.01-1).
    pub approach_speed: Real,
    /// Extra opening over the grasp's width while approaching, m (default 0.02, range 0-0.3);
    /// the opening is capped at the gripper's `max_width`.
    pub width_margin: Real,
    /// Closing time, s (default 0.5, range 0.05-5); the drive target ramps shut over the first
    /// half, and the squeeze after it ends early once the fingers stand still for 50 ms.
    pub close_time: Real,
    /// Lift along world +z, m (default 0.1, VGN's; range 0-1).
    pub lift_height: Real,
    /// Lift duration, s (default 0.5, range 0.05-10).
    pub lift_time: Real,
    /// Shake cycles after the lift, along world z and then grasp y (default 0 = off, range 0-20).
    pub shake_cycles: u32,
    /// Shake amplitude, m (default 0.02, range 0-0.1).
    pub shake_amplitude: Real,
    /// Shake frequency, Hz (default 2, range 0.1-10).
    pub shake_frequency: Real,
    /// The target's lowest point must end above this height, m (default 0.05, range 0-lift_height).
    pub hold_height: Real,
    /// A neighbour tilting more than this is disturbed, rad (default 15°, range 0-π).
    pub max_neighbour_tilt: Real,
    /// A neighbour moving more than this is disturbed, m (default 0.02, range 0-1).
    pub max_neighbour_shift: Real,
    /// Coulomb friction of the gripper's colliders (default 1.0, range 0-2); rapier averages
    /// it with the object's.
    pub gripper_friction: Real,
    /// In a scene at rest, start the approach's physics at its last step before the gripper
    /// comes within three steps' travel of a shape (at most the contact prediction distance,
    /// `WorldParams::contact_prediction_distance`), or at the grasp pose when it never does
    /// (default true): before that the physics only carries the gripper through empty space.
    /// False simulates every approach step.
    pub skip_free_approach: bool,
    /// Let the approach touch objects, as VGN's evaluation does (`allow_contact=True`): only an
    /// open gripper in collision at the pre-grasp pose fails, and what it meets on the way in is
    /// left to the physics (touching the table still aborts). False (default, VGN's data
    /// generation) also fails a grasp whose open gripper intersects the scene at the grasp pose.
    pub allow_contact: bool,
    /// The planner and its noise.
    pub planner: PlannerParams,
}

impl Default for GraspConfig {
    fn default() -> Self {
        GraspConfig {
            world: WorldParams::default(),
            pregrasp_distance: 0.05,
            approach_speed: 0.1,
            width_margin: 0.02,
            close_time: 0.5,
            lift_height: 0.1,
            lift_time: 0.5,
            shake_cycles: 0,
            shake_amplitude: 0.02,
            shake_frequency: 2.0,
            hold_height: 0.05,
            max_neighbour_tilt: 15f64.to_radians(),
            max_neighbour_shift: 0.02,
            gripper_friction: 1.0,
            skip_free_approach: true,
            allow_contact: false,
            planner: PlannerParams::default(),
        }
    }
}

impl GraspConfig {
    /// Checks every knob against its documented range.
    pub fn validate(&self) -> Result<(), SimError> {
        let p = &self.planner;
        let checks: [(&'static str, Real, Real, Real); 18] = [
            ("pregrasp_distance", self.pregrasp_distance, 0.0, 0.3),
            ("approach_speed", self.approach_speed, 0.01, 1.0),
            ("width_margin", self.width_margin, 0.0, 0.3),
            ("close_time", self.close_time, 0.05, 5.0),
            ("lift_height", self.lift_height, 0.0, 1.0),
            ("lift_time", self.lift_time, 0.05, 10.0),
            ("shake_amplitude", self.shake_amplitude, 0.0, 0.1),
            ("shake_frequency", self.shake_frequency, 0.1, 10.0),
            ("hold_height", self.hold_height, 0.0, self.lift_height.max(0.0)),
            ("max_neighbour_tilt", self.max_neighbour_tilt, 0.0, std::f64::consts::PI),
            ("max_neighbour_shift", self.max_neighbour_shift, 0.0, 1.0),
            ("gripper_friction", self.gripper_friction, 0.0, 2.0),
            ("planner.noise_scale", p.noise_scale, 0.0, 10.0),
            ("planner.position_sigma", p.position_sigma, 0.0, 0.05),
            ("planner.drift_per_metre", p.drift_per_metre, 0.0, 0.1),
            ("planner.rotation_sigma", p.rotation_sigma, 0.0, 0.3),
            ("planner.start_height", p.start_height, 0.1, 2.0),
            ("planner.step", p.step, 0.005, 0.5),
        ];
        for (field, value, lo, hi) in checks {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(SimError::BadConfig {
                    field,
                    value: value.to_string(),
                    reason: format!("must be in {lo}-{hi}"),
                });
            }
        }
        if !(0.0..=1.0).contains(&p.rotation_weight) {
            return Err(SimError::BadConfig {
                field: "planner.rotation_weight",
                value: p.rotation_weight.to_string(),
                reason: "must be in 0-1".into(),
            });
        }
        if !(1..=100_000).contains(&p.max_iterations) || self.shake_cycles > 20 {
            return Err(SimError::BadConfig {
                field: "planner.max_iterations/shake_cycles",
                value: format!("{}/{}", p.max_iterations, self.shake_cycles),
                reason: "must be in 1-100000 and 0-20".into(),
            });
        }
        Ok(())
    }
}
