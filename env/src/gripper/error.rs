use std::path::PathBuf;

/// Why a gripper could not be loaded. Every variant names the file, the element and the value.
#[derive(thiserror::Error, Debug)]
pub enum GripperError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The URDF is not well-formed XML or does not follow the URDF schema.
    #[error("{path}: URDF parse error: {message}")]
    Parse {
        /// The URDF file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// The manifest is not valid JSON or lacks a field; fix the manifest.
    #[error("{path}: manifest: {message}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// The JSON parser's message.
        message: String,
    },
    /// A manifest field has a value that cannot be used.
    #[error("{path}: manifest field {field}: value {value}: {reason}")]
    BadManifest {
        /// The manifest file.
        path: PathBuf,
        /// The field, e.g. `max_width`.
        field: &'static str,
        /// The value as found.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A URDF element has a value that cannot be used.
    #[error("{path}: {element}: value {value}: {reason}")]
    BadElement {
        /// The URDF file.
        path: PathBuf,
        /// The element, e.g. `joint finger_joint <limit>`.
        element: String,
        /// The value as found.
        value: String,
        /// What is wrong with it (and how to fix it).
        reason: String,
    },
    /// A moving joint has no `<limit>`: urdf-rs reads that as [0, 0] and the joint would lock.
    #[error("{path}: joint {joint} ({kind}) has no <limit lower upper effort>; add one")]
    MissingLimit {
        /// The URDF file.
        path: PathBuf,
        /// The joint's name.
        joint: String,
        /// `prismatic` or `revolute`.
        kind: &'static str,
    },
    /// The URDF uses an element this importer does not simulate.
    #[error("{path}: {element}: unsupported: {reason}")]
    Unsupported {
        /// The URDF file.
        path: PathBuf,
        /// The element, e.g. `joint base_float (floating)`.
        element: String,
        /// Why, and what to use instead.
        reason: String,
    },
    /// A collision mesh could not be found or read.
    #[error("{path}: link {link} <mesh filename={filename:?}>: {reason}")]
    Mesh {
        /// The URDF file.
        path: PathBuf,
        /// The link that uses the mesh.
        link: String,
        /// The filename attribute as written.
        filename: String,
        /// What went wrong (resolved path included).
        reason: String,
    },
}
