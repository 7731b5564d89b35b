/// Why a scene could not be turned into a physics world.
#[derive(thiserror::Error, Debug)]
pub enum SimError {
    /// An object has no usable convex piece (for example all its hull points are coplanar).
    #[error("object {object}: convex piece {part} is degenerate ({points} points, no volume)")]
    DegeneratePart {
        /// The object id.
        object: String,
        /// Index of the piece.
        part: usize,
        /// How many points it has.
        points: usize,
    },
    /// An object has a mass or friction that rapier cannot use.
    #[error("object {object}: field {field}: value {value} must be finite and positive")]
    BadMaterial {
        /// The object id.
        object: String,
        /// `mass` or `friction`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A grasp-trial knob is outside its documented range.
    #[error("grasp config field {field}: value {value}: {reason}")]
    BadConfig {
        /// The field, e.g. `lift_height`.
        field: &'static str,
        /// The value.
        value: String,
        /// The allowed range.
        reason: String,
    },
    /// A grasp has a non-finite pose or a width outside the gripper's range.
    #[error("grasp {index}: field {field}: value {value}: {reason}")]
    BadGrasp {
        /// Index of the grasp in the batch (0 for a single trial).
        index: usize,
        /// `pose`, `width` or `target`.
        field: &'static str,
        /// The value.
        value: String,
        /// What is wrong.
        reason: String,
    },
}
