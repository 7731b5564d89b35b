use crate::gripper::GripperError;
use crate::scene::SceneError;
use crate::sensing::SensingError;
use crate::sim::SimError;

/// Why the env could not be built, reset or stepped.
#[derive(thiserror::Error, Debug)]
pub enum EnvError {
    /// A knob of [`super::EnvParams`] or a reset option is outside its documented range.
    #[error("env parameter {field}: value {value}: {reason}")]
    BadParameter {
        /// The field, e.g. `target`.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// An action is NaN or infinite, or has the wrong length; fix the policy's output.
    #[error("action[{index}]: value {value}: {reason}")]
    BadAction {
        /// The offending component (0-2 position, 3-6 quaternion, 7 width), or the length.
        index: usize,
        /// The value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// `step` before the first `reset`, or after the episode ended.
    #[error("{0}")]
    Order(&'static str),
    /// The scene set is unusable (empty split, replica without its scene, ...).
    #[error("scene set {path}: {reason}")]
    SceneSet {
        /// The scene directory.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A scene could not be loaded or rearranged.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A scene could not be observed (a camera looks away or sits inside an object).
    #[error(transparent)]
    Sensing(#[from] SensingError),
    /// A grasp trial could not run.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The gripper could not be loaded.
    #[error(transparent)]
    Gripper(#[from] GripperError),
}

impl EnvError {
    /// A [`EnvError::BadParameter`].
    pub fn parameter(field: &'static str, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        EnvError::BadParameter { field, value: value.to_string(), reason: reason.into() }
    }
}
