//! The env's reset/step state machine, behind Python's `R2S2RGrasp` and
//! `R2S2RClutterRemoval`: scene draws, variants, target rules, observations, normalized grasp
//! actions and the clutter-removal protocol. Python only marshals to and from [`GraspEnv`].

pub use self::action::{ACTION_LEN, decode_action, encode_grasp};
pub use self::env_observation::EnvObservation;
pub use self::env_params::{
    BATCH_RANGE, ClutterParams, DEFAULT_GRIPPER, DEFAULT_RENDER_SIZE, DEFAULT_SCENES, DEFAULT_SPLIT, EnvParams,
    ObsMode, ObsParams, TargetRule, Variant, Workspace,
};
pub use self::env_settings::EnvSettings;
pub use self::error::EnvError;
pub use self::grasp_env::{
    EnvInfo, EnvSpec, EpisodeLog, GraspEnv, PROTOCOL_VERSION, ResetOptions, StepResult, replay_many, reset_many,
    reward, step_many,
};
pub use self::scene_set::SceneSet;

mod action;
mod env_observation;
mod env_params;
mod env_settings;
mod error;
mod grasp_env;
mod process_pool;
mod scene_set;
