use crate::grasp::GraspError;
use crate::gripper::GripperError;
use crate::io::OutputError;
use crate::objects::ObjectError;
use crate::reconstruct::ReconstructError;
use crate::scene::SceneError;
use crate::sensing::SensingError;
use crate::sim::SimError;

/// Why a stage failed: the error of the module that failed, unchanged.
#[derive(thiserror::Error, Debug)]
pub enum StageError {
    /// A scene could not be read or written.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An object of the retrieval database could not be built.
    #[error(transparent)]
    Object(#[from] ObjectError),
    /// Observing, or reading or writing an observation, failed.
    #[error(transparent)]
    Sensing(#[from] SensingError),
    /// Reconstruction failed.
    #[error(transparent)]
    Reconstruct(#[from] ReconstructError),
    /// Labelling failed.
    #[error(transparent)]
    Grasp(#[from] GraspError),
    /// The grasp world could not be built.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The gripper could not be loaded.
    #[error(transparent)]
    Gripper(#[from] GripperError),
    /// An output could not be written where it was asked for.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A stage argument is out of range.
    #[error("{field}: value {value}: {reason}")]
    Argument {
        /// The argument.
        field: &'static str,
        /// Its value.
        value: String,
        /// Why it is refused.
        reason: String,
    },
}
