use std::path::PathBuf;

use crate::sensing::SensingError;
use crate::sim::SimError;

/// Why candidates could not be sampled or labelled, or a label file not read or written.
#[derive(thiserror::Error, Debug)]
pub enum GraspError {
    /// A knob is outside its documented range.
    #[error("label parameter {field}: value {value}: {reason}")]
    BadParameter {
        /// The field, e.g. `trials`.
        field: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        reason: String,
    },
    /// The scene has nothing to grasp.
    #[error("scene {scene}: {reason}")]
    BadScene {
        /// The scene id.
        scene: String,
        /// What is wrong.
        reason: String,
    },
    /// Building the world or running a trial failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Rendering the training inputs failed.
    #[error(transparent)]
    Sensing(#[from] SensingError),
    /// The run was stopped before every candidate was labelled; what was done is kept.
    #[error("labelling interrupted after {done} of {total} candidates; run again to resume")]
    Interrupted {
        /// Candidates labelled and saved.
        done: usize,
        /// Candidates in the run.
        total: usize,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A label file or a resume record is malformed.
    #[error("{path}: field {field}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// The entry or field.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

impl GraspError {
    pub(crate) fn parameter(field: &'static str, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        GraspError::BadParameter { field, value: value.to_string(), reason: reason.into() }
    }
}
