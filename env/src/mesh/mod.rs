//! Triangle meshes: the type, its file formats, repair, simplification, convex decomposition, topology checks,
//! surface sampling, inside tests and reconstruction scores.

pub use self::decompose::{DecompositionParams, convex_decompose, convex_decompose_cached};
pub use self::error::MeshError;
pub use self::file::{MAX_MESH_BYTES, MAX_MESH_LINE_BYTES, read_mesh, write_mesh};
pub(crate) use self::file::{check_line_lengths, read_mesh_bytes};
pub use self::inside::InsideTest;
pub use self::metrics::{MeshTopology, ShapeMetrics, ShapeMetricsParams};
pub use self::obj::{parse_obj, read_obj, write_obj};
pub use self::ply::{MAX_PLY_HEADER_BYTES, parse_ply, read_parts_ply, read_ply, write_parts_ply, write_ply};
pub use self::repair::{RepairParams, RepairReport, repair_mesh, weld_vertices};
pub use self::sample::{AreaSampler, sample_surface};
pub use self::simplify::simplify;
pub use self::stl::{parse_stl, read_stl, write_stl};
pub use self::tri_mesh::TriMesh;

mod decompose;
mod error;
mod file;
mod inside;
mod metrics;
mod obj;
mod ply;
mod repair;
mod sample;
mod simplify;
mod stl;
mod tri_mesh;
