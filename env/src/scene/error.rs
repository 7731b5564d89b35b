use std::path::PathBuf;

use crate::io::OutputError;
use crate::mesh::MeshError;
use crate::objects::ObjectError;
use crate::sim::SimError;

/// Why a scene could not be sampled, settled, read or written.
#[derive(thiserror::Error, Debug)]
pub enum SceneError {
    /// No pose was found for an object within the retry budget; enlarge the table region or
    /// lower the object count.
    #[error("scene {scene}: object {object} could not be placed without collision in {attempts} attempts")]
    CannotPlace {
        /// The scene id.
        scene: String,
        /// The object that did not fit.
        object: String,
        /// How many scene-level attempts were made.
        attempts: usize,
    },
    /// Every attempt left an object tipped over or still moving after settling.
    #[error("scene {scene}: no stable arrangement in {attempts} attempts ({reason})")]
    Unstable {
        /// The scene id.
        scene: String,
        /// How many attempts were made.
        attempts: usize,
        /// What went wrong on the last attempt.
        reason: String,
    },
    /// The pool of objects to draw from is too small or a parameter is out of range.
    #[error("field {field}: value {value} {reason}")]
    BadParameter {
        /// The parameter.
        field: String,
        /// Its value.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A scene file does not follow the format.
    #[error("{path}: field {field}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// The field at fault.
        field: String,
        /// What is wrong, with the value.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An output folder could not be written where it was asked for.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// An object could not be built.
    #[error(transparent)]
    Object(#[from] ObjectError),
    /// A mesh could not be read or written.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The physics world could not be built.
    #[error(transparent)]
    Sim(#[from] SimError),
}
