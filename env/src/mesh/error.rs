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
    /// The file name's extension is not a mesh format this crate reads.
    #[error("{path}: unknown mesh file extension {extension:?} (expected .obj, .stl or .ply)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The extension as found, without the dot (empty when there is none).
        extension: String,
    },
    /// Repair could not turn the mesh into a closed, manifold, outward surface.
    #[error(
        "{what}: cannot be made watertight: {reason} \
         ({boundary_edges} boundary edges, {non_manifold_edges} non-manifold edges left)"
    )]
    NotRepairable {
        /// The mesh (a file name, or `mesh`).
        what: String,
        /// What is left that repair does not fix, with the limit it exceeds.
        reason: String,
        /// Undirected edges used by one triangle after repair.
        boundary_edges: usize,
        /// Undirected edges used by more than two triangles after repair.
        non_manifold_edges: usize,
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

    /// The same error with the mesh named `what` (for example its file) where it had a generic name.
    pub fn named(self, what: &str) -> Self {
        match self {
            MeshError::NotRepairable { reason, boundary_edges, non_manifold_edges, .. } => {
                MeshError::NotRepairable { what: what.into(), reason, boundary_edges, non_manifold_edges }
            }
            MeshError::Invalid { reason, .. } => MeshError::Invalid { what: what.into(), reason },
            other => other,
        }
    }
}
