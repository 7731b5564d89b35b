//! The one error type of the sensing module.

/// Why a sensing step refused its input. Every message names the field and the offending value.
#[derive(thiserror::Error, Debug)]
pub enum SensingError {
    /// A camera intrinsic is out of range: sizes must be positive, focal lengths positive and
    /// finite, principal points finite. Fix the named field.
    #[error("camera intrinsics: {field} = {value} is invalid ({reason})")]
    Intrinsics {
        /// The offending field (`width`, `fx`, ...).
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// A camera pose is not a finite rigid transform.
    #[error("camera {camera}: extrinsics are not finite ({value})")]
    Extrinsics {
        /// Index of the camera in its list.
        camera: usize,
        /// The pose, as text.
        value: String,
    },
    /// The camera centre lies inside an object, so every ray starts in a solid. Move the camera
    /// out (a larger rig radius or height).
    #[error("camera {camera}: centre {position:?} lies inside object {object} (instance id {instance})")]
    CameraInsideObject {
        /// Index of the camera.
        camera: usize,
        /// Camera centre in the world frame, m.
        position: [f64; 3],
        /// Index of the object in the scene.
        object: usize,
        /// Its instance id in masks (index + 1).
        instance: u16,
    },
    /// The table centre is behind the camera or outside its image, so the view would not show
    /// the scene. Aim the camera at the table.
    #[error("camera {camera}: looks away from the table (table centre at camera-frame {centre:?})")]
    LookingAway {
        /// Index of the camera.
        camera: usize,
        /// The table centre (world origin) in the camera frame, m.
        centre: [f64; 3],
    },
    /// A parameter is out of its documented range.
    #[error("{field} = {value} is invalid ({reason})")]
    Parameter {
        /// The offending field (`tsdf.resolution`, `noise.level`, ...).
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// Array sizes disagree (for example a depth image that is not width × height).
    #[error("{what}: expected {expected} values, got {got}")]
    Shape {
        /// Which array.
        what: String,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// A `.npz` file is malformed or lacks an array.
    #[error("npz {path}: {reason}")]
    Npz {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// An input file is readable but its content is wrong (a missing field, a bad value).
    #[error("{path}: {reason}")]
    BadFile {
        /// The file.
        path: String,
        /// What is wrong, naming the field and the value.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl SensingError {
    /// A [`SensingError::Parameter`] for `field = value`.
    pub fn parameter(field: &'static str, value: impl std::fmt::Display, reason: &'static str) -> Self {
        SensingError::Parameter { field, value: value.to_string(), reason }
    }

    /// A [`SensingError::Io`] for `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        SensingError::Io { path: path.display().to_string(), source }
    }
}
