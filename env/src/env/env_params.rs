use std::ops::RangeInclusive;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::EnvError;
use crate::math::Real;
use crate::scene::SceneParams;
use crate::sensing::{CameraRig, Intrinsics, NoiseModel, TsdfParams};
use crate::sim::GraspConfig;

/// The scene set an env loads unless told otherwise: the package's shipped set, which the
/// caller resolves to a folder (the core never guesses where a package put its data).
pub const DEFAULT_SCENES: &str = "default";

/// The split of the scene set an env samples from unless told otherwise ([`super::SceneSet::load`]).
pub const DEFAULT_SPLIT: &str = "test";

/// The gripper an env grasps with unless told otherwise: a shipped gripper's folder name.
pub const DEFAULT_GRIPPER: &str = "panda";

/// Width and height of each of the two views of [`super::GraspEnv::render_rgb`] unless told
/// otherwise, pixels: the observation's default size.
pub const DEFAULT_RENDER_SIZE: [usize; 2] = [320, 240];

/// Allowed number of envs in one batch ([`super::GraspEnv::batch`]).
pub const BATCH_RANGE: RangeInclusive<usize> = 1..=4096;

/// Which version of the chosen scene an episode runs in (the paper's two test settings).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// The scene as stored.
    #[default]
    Original,
    /// The same objects at new poses, sampled and settled from a seed derived from the
    /// episode's ([`crate::scene::rearrange_scene`]).
    Rearranged,
}

/// How an episode's target object is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetRule {
    /// No target: a grasp counts for the object nearest to its TCP (VGN's and CGN's
    /// evaluation, where any lifted object is a success).
    #[default]
    Any,
    /// A uniformly random object, drawn from the episode seed.
    Random,
    /// The object whose base is nearest to the table centre in x and y.
    NearestCentre,
}

/// What the observation holds besides the target id; every mode carries instance labels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsMode {
    /// Per view: z-depth (m) and the instance mask.
    #[default]
    Depth,
    /// A fixed number of world-frame points fused from every view, each with its instance id.
    Pointcloud,
    /// A VGN-layout TSDF grid fused from every view, with the majority instance id of the
    /// points in each voxel.
    Tsdf,
}

macro_rules! names {
    ($t:ty, $field:literal, $($name:literal => $v:path),+) => {
        impl $t {
            /// The snake_case name, as in Python.
            pub fn name(self) -> &'static str {
                match self { $($v => $name,)+ }
            }
        }
        impl FromStr for $t {
            type Err = EnvError;
            fn from_str(s: &str) -> Result<Self, EnvError> {
                match s {
                    $($name => Ok($v),)+
                    other => Err(EnvError::parameter($field, format!("{other:?}"),
                        concat!("expected one of: ", $($name, " "),+))),
                }
            }
        }
    };
}
names!(Variant, "variant", "original" => Variant::Original, "rearranged" => Variant::Rearranged);
names!(TargetRule, "target", "any" => TargetRule::Any, "random" => TargetRule::Random,
    "nearest_centre" => TargetRule::NearestCentre);
names!(ObsMode, "obs_mode", "depth" => ObsMode::Depth, "pointcloud" => ObsMode::Pointcloud,
    "tsdf" => ObsMode::Tsdf);

/// The box that normalized action positions map onto, and that point clouds and the TSDF
/// cover, m. The default spans the shipped scenes' 0.6 m × 0.6 m region with 5 cm to spare and
/// reaches 45 cm above the table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    /// Minimum corner (default (−0.35, −0.35, −0.05)).
    pub min: [Real; 3],
    /// Maximum corner (default (0.35, 0.35, 0.45)).
    pub max: [Real; 3],
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace { min: [-0.35, -0.35, -0.05], max: [0.35, 0.35, 0.45] }
    }
}

impl Workspace {
    /// The TSDF cube over the workspace: its floor and x-y corner, and the larger x-y edge.
    pub fn tsdf_params(&self, resolution: usize) -> TsdfParams {
        let size = (self.max[0] - self.min[0]).max(self.max[1] - self.min[1]);
        TsdfParams { origin: self.min, size, resolution, ..TsdfParams::default() }
    }

    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: &[Real; 3]) -> bool {
        (0..3).all(|i| (self.min[i]..=self.max[i]).contains(&p[i]))
    }
}

/// How the env observes its scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObsParams {
    /// What the observation holds (default depth).
    pub mode: ObsMode,
    /// The cameras (default: a ring of 3 at radius 0.6 m, height 0.5 m, which between them
    /// see every object of the shipped scenes; a lower-cost setting than `observe`'s 6).
    pub rig: CameraRig,
    /// Intrinsics of every camera (default 320 × 240 with a 57.8° horizontal field of view:
    /// `observe`'s camera at half resolution, a quarter of the ray-casting cost).
    pub intrinsics: Intrinsics,
    /// Depth noise (default none; the paper's simulated tests use SimKinect).
    pub noise: NoiseModel,
    /// Noise strength, 0 = none, 1 = the reference model (default 1, range 0-10).
    pub level: Real,
    /// Points per point-cloud observation (default 4096, range 1-1000000).
    pub points: usize,
    /// TSDF voxels per edge (default 40, VGN's; range 1-256).
    pub tsdf_resolution: usize,
}

impl Default for ObsParams {
    fn default() -> Self {
        ObsParams {
            mode: ObsMode::Depth,
            rig: CameraRig::Ring { count: 3, radius: 0.6, height: 0.5 },
            intrinsics: ObsParams::intrinsics_of_size(320, 240),
            noise: NoiseModel::None,
            level: 1.0,
            points: 4096,
            tsdf_resolution: 40,
        }
    }
}

impl ObsParams {
    /// Intrinsics of `width × height` pixels with the field of view of sensing's default
    /// camera (57.8° horizontal, square pixels, centred principal point): how the env's image
    /// size is chosen, so that a smaller image sees the same scene at a lower resolution.
    pub fn intrinsics_of_size(width: usize, height: usize) -> Intrinsics {
        Intrinsics::from_fov(width, height, Intrinsics::default().horizontal_fov())
    }
}

/// The clutter-removal protocol of VGN and GIGA: a successful grasp removes its object, and
/// attempts go on until the scene is cleared, nothing graspable is left, or the limits below.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClutterParams {
    /// Failed attempts in a row that end the round (default 2, VGN's; range 1-100).
    pub max_consecutive_failures: u32,
    /// Attempts per round, 0 = twice the scene's objects (default 0).
    pub max_attempts: usize,
}

impl Default for ClutterParams {
    fn default() -> Self {
        ClutterParams { max_consecutive_failures: 2, max_attempts: 0 }
    }
}

/// Every knob of the env. One episode is one grasp attempt, or one clutter-removal round when
/// `clutter` is set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvParams {
    /// Original or rearranged scenes (default original).
    pub variant: Variant,
    /// How the target object is chosen (default any).
    pub target: TargetRule,
    /// The observation.
    pub obs: ObsParams,
    /// The grasp trial, planner noise included (default: [`GraspConfig::default`]).
    pub grasp: GraspConfig,
    /// Where actions land (default: [`Workspace::default`]).
    pub workspace: Workspace,
    /// Clutter removal instead of a single grasp (default off).
    pub clutter: Option<ClutterParams>,
    /// How rearranged scenes are sampled (default: [`SceneParams::default`], the scene
    /// generator's).
    #[serde(skip)]
    pub rearrange: SceneParams,
}

impl Default for EnvParams {
    fn default() -> Self {
        EnvParams {
            variant: Variant::Original,
            target: TargetRule::Any,
            obs: ObsParams::default(),
            grasp: GraspConfig::default(),
            workspace: Workspace::default(),
            clutter: None,
            rearrange: SceneParams::default(),
        }
    }
}

impl EnvParams {
    /// Checks every knob against its documented range.
    pub fn validate(&self) -> Result<(), EnvError> {
        self.grasp.validate()?;
        self.obs.intrinsics.validate()?;
        let o = &self.obs;
        if !(o.level.is_finite() && (0.0..=10.0).contains(&o.level)) {
            return Err(EnvError::parameter("obs.level", o.level, "must be in 0-10"));
        }
        if !(1..=1_000_000).contains(&o.points) {
            return Err(EnvError::parameter("obs.points", o.points, "must be in 1-1000000"));
        }
        if !(1..=256).contains(&o.tsdf_resolution) {
            return Err(EnvError::parameter("obs.tsdf_resolution", o.tsdf_resolution, "must be in 1-256"));
        }
        let w = &self.workspace;
        if (0..3).any(|i| !(w.min[i].is_finite() && w.max[i].is_finite() && w.min[i] < w.max[i])) {
            return Err(EnvError::parameter(
                "workspace",
                format!("{:?}..{:?}", w.min, w.max),
                "must be finite with min < max on every axis",
            ));
        }
        if let Some(c) = &self.clutter
            && !(1..=100).contains(&c.max_consecutive_failures)
        {
            return Err(EnvError::parameter(
                "clutter.max_consecutive_failures",
                c.max_consecutive_failures,
                "must be in 1-100",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn default_intrinsics_are_the_half_size_default_camera() {
        // The env's observations were first defined with these numbers; the sized intrinsics
        // must reproduce them exactly, or every seeded observation would change.
        let k = ObsParams::default().intrinsics;
        assert_eq!(k, Intrinsics { width: 320, height: 240, fx: 290.0, fy: 290.0, cx: 159.5, cy: 119.5 });
    }
}
