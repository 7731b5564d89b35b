use rapier3d::prelude::RigidBodyHandle;

use super::Scene;
use crate::math::{Real, tilt_angle};
use crate::sim::{SceneWorld, WorldParams};

/// When a settled scene counts as at rest and upright.
#[derive(Clone, Debug, PartialEq)]
pub struct SettleParams {
    /// Physics settings.
    pub world: WorldParams,
    /// Longest simulated settling time, s (default 3).
    pub max_time: Real,
    /// An object is at rest below this linear speed, m/s (default 0.002).
    pub rest_speed: f32,
    /// An object is at rest below this angular speed, rad/s (default 0.02).
    pub rest_angular_speed: f32,
    /// Every object must stay at rest this long, s (default 0.1).
    pub rest_time: Real,
    /// Most an object may tilt from upright, radians (default 5°).
    pub max_tilt: Real,
    /// Angular damping while settling, 1/s (default 20). Settling is a relaxation to rest, not a
    /// trajectory anyone observes; damping stops the spurious spin that some thin-walled
    /// compounds (small bowls) pick up on first contact in rapier 0.36.
    pub angular_damping: f32,
    /// The settled scene, as written, must fall asleep within this time with no damping, s
    /// (default 2; 0 skips the check). Grasp trials run undamped and simulate whatever stays
    /// awake: a bowl that spins on without damping (contact clustering in rapier 0.36 can keep
    /// a many-piece compound rocking) would slow every trial and disturb its neighbours.
    pub undamped_rest_time: Real,
    /// Objects start this far above their placed pose, m (default 0.001): exactly touching
    /// contacts can get a wrong first normal in rapier 0.36 (`regress_hull_face_jitter.rs`).
    pub drop_height: Real,
}

impl Default for SettleParams {
    fn default() -> Self {
        SettleParams {
            world: WorldParams::default(),
            max_time: 3.0,
            rest_speed: 0.002,
            rest_angular_speed: 0.02,
            rest_time: 0.1,
            max_tilt: 5f64.to_radians(),
            drop_height: 0.001,
            angular_damping: 20.0,
            undamped_rest_time: 2.0,
        }
    }
}

/// Lets gravity act on the scene until every object is at rest, then writes the final poses
/// back. Fails (with the reason) if something is still moving or has tipped over.
pub fn settle_scene(scene: &mut Scene, params: &SettleParams) -> Result<(), String> {
    for obj in &mut scene.objects {
        obj.pose.translation.vector.z += params.drop_height;
    }
    let mut sw = SceneWorld::build(scene, &params.world).map_err(|e| e.to_string())?;
    for h in &sw.bodies {
        sw.world.bodies[*h].set_angular_damping(params.angular_damping);
    }
    let dt = params.world.dt as Real;
    let steps = (params.max_time / dt).ceil() as usize;
    let rest_steps = (params.rest_time / dt).ceil() as usize;
    let mut still = 0;
    let mut rested = false;
    for _ in 0..steps {
        sw.world.step();
        let (v, w) = sw.max_speeds();
        still = if v < params.rest_speed && w < params.rest_angular_speed { still + 1 } else { 0 };
        if still >= rest_steps {
            rested = true;
            break;
        }
    }
    for (i, obj) in scene.objects.iter_mut().enumerate() {
        obj.pose = round_pose(&sw.pose(i));
        let tilt = tilt_angle(&obj.pose.rotation);
        if tilt > params.max_tilt {
            return Err(format!("{} tilted {:.1}° after settling", obj.model.id, tilt.to_degrees()));
        }
    }
    if !rested {
        let (v, w) = sw.max_speeds();
        return Err(format!("still moving after {} s ({v:.4} m/s, {w:.4} rad/s)", params.max_time));
    }
    falls_asleep_undamped(scene, params)
}

/// Whether `scene` at its written poses falls asleep within `undamped_rest_time` in the world
/// grasp trials use; names the fastest object when it does not.
fn falls_asleep_undamped(scene: &Scene, params: &SettleParams) -> Result<(), String> {
    if params.undamped_rest_time <= 0.0 {
        return Ok(());
    }
    let mut sw = SceneWorld::build(scene, &params.world).map_err(|e| e.to_string())?;
    if sw.step_until_asleep((params.undamped_rest_time / params.world.dt as Real).ceil() as usize) {
        return Ok(());
    }
    let speed = |h: &RigidBodyHandle| sw.world.bodies[*h].angvel().length() + sw.world.bodies[*h].linvel().length();
    let (i, h) =
        sw.bodies.iter().enumerate().max_by(|a, b| speed(a.1).total_cmp(&speed(b.1))).expect("a scene has objects");
    let b = &sw.world.bodies[*h];
    Err(format!(
        "{} does not come to rest without damping within {} s ({:.4} m/s, {:.4} rad/s)",
        scene.objects[i].model.id,
        params.undamped_rest_time,
        b.linvel().length(),
        b.angvel().length()
    ))
}

/// Rounds a pose to 1 µm and 1e-9 in the quaternion, so that scene files carry no float noise
/// below what the physics resolves.
pub(crate) fn round_pose(p: &crate::math::Isometry3) -> crate::math::Isometry3 {
    let r = |x: Real, s: Real| (x * s).round() / s;
    let t = p.translation.vector.map(|x| r(x, 1e6));
    let q = p.rotation.quaternion();
    let q = nalgebra::Quaternion::new(r(q.w, 1e9), r(q.i, 1e9), r(q.j, 1e9), r(q.k, 1e9));
    // Rounding moves the norm by at most ~2e-9; renormalising would undo the rounding.
    crate::math::Isometry3::from_parts(t.into(), nalgebra::UnitQuaternion::new_unchecked(q))
}
