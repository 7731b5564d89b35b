use crate::mesh::MeshError;

/// Why an object could not be built or imported.
#[derive(thiserror::Error, Debug)]
pub enum ObjectError {
    /// A category name that is not one of bottle, bowl, can, mug.
    #[error("category: unknown value {0:?} (expected one of bottle, bowl, can, mug)")]
    UnknownCategory(String),
    /// An up-axis name that is not y or z.
    #[error("up: unknown value {0:?} (expected y or z)")]
    UnknownUpAxis(String),
    /// An object id that cannot become a file name.
    #[error("object id: {reason}")]
    BadId {
        /// Why, with the id.
        reason: String,
    },
    /// A shape parameter outside its valid range.
    #[error("object {id}: field {field}: value {value} {reason}")]
    BadParameter {
        /// The object.
        id: String,
        /// The parameter.
        field: String,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: String,
    },
    /// The generated or imported mesh does not bound a solid.
    #[error("object {id}: mesh is not watertight: {reason}")]
    NotWatertight {
        /// The object.
        id: String,
        /// Which check failed.
        reason: String,
    },
    /// An imported mesh is not the size of a household object (1 cm to 1 m), usually a unit mistake.
    #[error("{}: largest extent {largest} m is outside 0.01-1 m for a household object{hint}", path.display())]
    BadSize {
        /// The file.
        path: std::path::PathBuf,
        /// Largest side of the bounding box after scaling, m.
        largest: f64,
        /// A suggested `--scale`, when one unit mistake explains the size (may be empty).
        hint: String,
    },
    /// Reading or writing the mesh failed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}
