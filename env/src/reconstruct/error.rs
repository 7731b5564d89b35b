use crate::mesh::MeshError;
use crate::sensing::SensingError;

/// Why an object or a scene could not be reconstructed.
#[derive(thiserror::Error, Debug)]
pub enum ReconstructError {
    /// A parameter is out of range.
    #[error("field {field}: value {value} {reason}")]
    BadParameter {
        /// The parameter.
        field: String,
        /// Its value.
        value: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The point cloud cannot be normalized (empty, or not finite).
    #[error("object cloud: {reason}")]
    BadCloud {
        /// What is wrong with it.
        reason: String,
    },
    /// The occupancy callback broke its contract.
    #[error("occupancy callback: {reason}")]
    Occupancy {
        /// What it returned.
        reason: String,
    },
    /// The isosurface is empty: no grid point reached the threshold.
    #[error("isosurface is empty: no occupancy value reached the threshold {threshold}")]
    EmptySurface {
        /// The threshold, in logit space.
        threshold: f32,
    },
    /// The observation and the scene do not fit together.
    #[error("{what}: {reason}")]
    Mismatch {
        /// The item at fault.
        what: String,
        /// Why.
        reason: String,
    },
    /// The method built no object of the replica: each fell back to its convex hull or was
    /// left out, so the replica would be the hull baseline under the method's name.
    #[error(
        "{method} built none of the {objects} objects (each fell back to its convex hull or was left out; first: {first}); allow_fallback (--allow-fallback) accepts such a replica"
    )]
    NothingBuilt {
        /// The method asked for.
        method: String,
        /// Objects in the observed scene.
        objects: usize,
        /// The first object's note: why it fell back.
        first: String,
    },
    /// A mesh operation failed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// Extracting clouds failed.
    #[error(transparent)]
    Sensing(#[from] SensingError),
}

impl ReconstructError {
    /// A [`ReconstructError::BadParameter`] for `field` with `value`.
    pub fn parameter(field: &str, value: impl std::fmt::Display, reason: &str) -> Self {
        ReconstructError::BadParameter { field: field.into(), value: value.to_string(), reason: reason.into() }
    }
}
