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
    /// An imported mesh encloses (almost) no volume: a sheet, an open shell or a triangle soup
    /// that repair closed around nothing, which would make an object of no mass.
    #[error(
        "{}: enclosed volume {volume:.3e} m³ is degenerate ({fraction:.2e} of its {box_volume:.3e} m³ bounding box; \
         a solid needs at least {min_fraction} of its box and {min_volume:e} m³)",
        path.display()
    )]
    DegenerateVolume {
        /// The file.
        path: std::path::PathBuf,
        /// Enclosed volume after repair and scaling, m³.
        volume: f64,
        /// Volume of the axis-aligned bounding box, m³.
        box_volume: f64,
        /// `volume / box_volume`.
        fraction: f64,
        /// The least fraction of the box accepted.
        min_fraction: f64,
        /// The least volume accepted, m³.
        min_volume: f64,
    },
    /// Reading or writing the mesh failed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}
