//! The env's settings as a user names them (`gym.make`'s keyword arguments, a server world's
//! settings), with the core's defaults, and their translation into [`EnvParams`].

use serde::{Deserialize, Serialize};

use super::{ClutterParams, DEFAULT_GRIPPER, DEFAULT_SCENES, DEFAULT_SPLIT, EnvError, EnvParams, ObsParams, Workspace};
use crate::math::Real;
use crate::sensing::{CameraRig, NoiseModel};
use crate::sim::GraspConfig;

/// Every setting of an env under its Python keyword name. Paths stay strings here: the caller
/// resolves `scenes`, `replica` and `gripper` (a package's shipped data, a server's allowed
/// folders). [`EnvSettings::default`] holds the core's defaults, which the Python signatures
/// read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvSettings {
    /// A scene directory, or `"default"` for the shipped set.
    pub scenes: String,
    /// The split of the set.
    pub split: String,
    /// `"original"` or `"rearranged"`.
    pub variant: String,
    /// A directory of replicas of the scenes, grasps run in them.
    pub replica: Option<String>,
    /// A shipped gripper's name, a gripper folder or a URDF file.
    pub gripper: String,
    /// `"depth"`, `"pointcloud"` or `"tsdf"`.
    pub obs_mode: String,
    /// The camera rig: `"ring"`, `"hemisphere"` or `"side"`.
    pub cameras: String,
    /// Cameras on the rig.
    pub num_cameras: usize,
    /// The rig's radius, m.
    pub camera_radius: Real,
    /// The rig's height, m.
    pub camera_height: Real,
    /// Width and height of each view, pixels.
    pub image_size: [usize; 2],
    /// `"none"`, `"kinect"` or `"gamma"`.
    pub noise: String,
    /// Noise strength.
    pub noise_level: Real,
    /// The planner's noise scale (0 = deterministic trials).
    pub planner_noise: Real,
    /// `"any"`, `"random"` or `"nearest_centre"`.
    pub target: String,
    /// Point-cloud size.
    pub points: usize,
    /// TSDF voxels per edge.
    pub tsdf_resolution: usize,
    /// Min xyz, max xyz, m.
    pub workspace: [Real; 6],
    /// Run the clutter-removal protocol.
    pub clutter: bool,
    /// Attempts per clutter-removal round (0 = twice the objects).
    pub max_attempts: usize,
    /// Failed attempts in a row that end a round.
    pub max_failures: u32,
}

impl Default for EnvSettings {
    fn default() -> Self {
        let p = EnvParams::default();
        let o = &p.obs;
        // The settings describe a ring by count, radius and height: the default rig is one.
        let (count, radius, height) = match o.rig {
            CameraRig::Ring { count, radius, height } => (count, radius, height),
            _ => unreachable!("the default rig is a ring"),
        };
        let c = ClutterParams::default();
        let w = p.workspace;
        EnvSettings {
            scenes: DEFAULT_SCENES.into(),
            split: DEFAULT_SPLIT.into(),
            variant: p.variant.name().into(),
            replica: None,
            gripper: DEFAULT_GRIPPER.into(),
            obs_mode: o.mode.name().into(),
            cameras: "ring".into(),
            num_cameras: count,
            camera_radius: radius,
            camera_height: height,
            image_size: [o.intrinsics.width, o.intrinsics.height],
            noise: o.noise.name().into(),
            noise_level: o.level,
            planner_noise: p.grasp.planner.noise_scale,
            target: p.target.name().into(),
            points: o.points,
            tsdf_resolution: o.tsdf_resolution,
            workspace: [w.min[0], w.min[1], w.min[2], w.max[0], w.max[1], w.max[2]],
            clutter: p.clutter.is_some(),
            max_attempts: c.max_attempts,
            max_failures: c.max_consecutive_failures,
        }
    }
}

impl EnvSettings {
    /// The env's knobs, with `grasp` as the trial (its planner noise replaced by
    /// `planner_noise`), checked against their ranges.
    pub fn params(&self, grasp: GraspConfig) -> Result<EnvParams, EnvError> {
        let mut grasp = grasp;
        grasp.planner.noise_scale = self.planner_noise;
        let w = self.workspace;
        let rig = CameraRig::from_settings(&self.cameras, self.num_cameras, self.camera_radius, self.camera_height)?;
        let params = EnvParams {
            variant: self.variant.parse()?,
            target: self.target.parse()?,
            obs: ObsParams {
                mode: self.obs_mode.parse()?,
                rig,
                intrinsics: ObsParams::intrinsics_of_size(self.image_size[0], self.image_size[1]),
                noise: self.noise.parse::<NoiseModel>()?,
                level: self.noise_level,
                points: self.points,
                tsdf_resolution: self.tsdf_resolution,
            },
            grasp,
            workspace: Workspace { min: [w[0], w[1], w[2]], max: [w[3], w[4], w[5]] },
            clutter: self.clutter.then_some(ClutterParams {
                max_consecutive_failures: self.max_failures,
                max_attempts: self.max_attempts,
            }),
            ..EnvParams::default()
        };
        params.validate()?;
        Ok(params)
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn default_settings_give_the_default_params() {
        let p = EnvSettings::default().params(GraspConfig::default()).unwrap();
        assert_eq!(p, EnvParams::default());
        let bad = EnvSettings { obs_mode: "lidar".into(), ..EnvSettings::default() };
        assert!(bad.params(GraspConfig::default()).unwrap_err().to_string().contains("obs_mode"));
    }
}
