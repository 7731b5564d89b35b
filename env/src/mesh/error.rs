use std::path::PathBuf;

/// Why a mesh could not be read, written or used.
#[derive(thiserror::Error, Debug)]
pub enum MeshError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file was read but its contents do not follow the format.
    #[error("{path}: {field}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// The element or property at fault (for example `element face` or `vertex 12`).
        field: String,
        /// What is wrong with it, with the offending value.
        reason: String,
    },
    /// The mesh has no triangles, or a triangle refers to a vertex that does not exist.
    #[error("{what}: {reason}")]
    Invalid {
        /// The mesh (a file name or an object id).
        what: String,
        /// What is wrong, with the offending value.
        reason: String,
    },
}

impl MeshError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        MeshError::Io { path: path.into(), source }
    }
    pub(crate) fn format(path: impl Into<PathBuf>, field: impl Into<String>, reason: impl Into<String>) -> Self {
        MeshError::Format { path: path.into(), field: field.into(), reason: reason.into() }
    }
}
