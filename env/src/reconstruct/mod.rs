//! Real2Sim: object meshes from object-level point clouds, placed by inverse normalization
//! (the paper's Algorithms 1 and 2), and the replica scene they make.
//!
//! Per object: outlier removal → [`Normalization`] → occupancy model → [`mise`] →
//! [`extract_isosurface`] → `T_WO` → convex decomposition. The occupancy model is anything
//! that implements [`OccupancyModel`] (ConvONet in Python, an analytic field in tests); the
//! baselines (ground truth, convex hull, retrieval) sit behind the same [`ShapeMethod`].

pub use self::cloud_check::{CloudCheckParams, CloudVerdict, check_cloud};
pub use self::error::ReconstructError;
pub use self::isosurface::extract_isosurface;
pub use self::mise::{MiseParams, OccupancyGrid, mise};
pub use self::normalization::Normalization;
pub use self::object_mesh::{ObjectReconstruction, reconstruct_object_mesh};
pub use self::occupancy_model::{MeshOccupancy, OccupancyModel};
pub use self::occupancy_samples::{OccupancySample, OccupancySampleParams, occupancy_samples};
pub use self::replica::{ReconstructParams, ReplicaReport, StageSeconds, reconstruct_scene};
pub use self::retrieval::{RetrievalDatabase, RetrievalParams};
pub use self::shape_method::ShapeMethod;

mod cloud_check;
mod error;
mod isosurface;
mod mise;
mod normalization;
mod object_mesh;
mod occupancy_model;
mod occupancy_samples;
mod replica;
mod retrieval;
mod shape_method;
