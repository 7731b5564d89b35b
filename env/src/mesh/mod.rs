//! Triangle meshes: the type, its file formats, repair, and topology checks.

pub use self::error::MeshError;
pub use self::metrics::MeshTopology;
pub use self::ply::{read_ply, write_ply};
pub use self::tri_mesh::TriMesh;

mod error;
mod metrics;
mod ply;
mod tri_mesh;
