//! r2s2r-env: the Rust core of r2s2r, a geometric Real2Sim2Real system for 6-DoF grasping in
//! tabletop clutter.
//!
//! The modules follow the data flow of the design: [`objects`] make watertight [`mesh`]es,
//! [`scene`] places them on a table and settles them with [`sim`] (rapier); [`sensing`] observes
//! scenes and [`reconstruct`] turns the observations into replicas; [`stage`] runs each stage
//! from files to files with a report.
//!
//! # Naming scheme
//! - Nouns are the paper's: `Scene`, `ObjectModel`, `ObjectSet`, `Category`.
//!   Knobs live in `*Params` structs; every module has one `*Error` enum.
//! - Functions are `verb_noun[_variant]`: `sample_scene`, `settle_scene`, `read_mesh`.
//! - Units are SI (metres, kilograms, seconds, radians). World z is up and the table top is
//!   the plane z = 0.
#![warn(missing_docs)]

pub mod bench;
pub mod env;
pub mod grasp;
pub mod gripper;
pub mod io;
pub mod math;
pub mod mesh;
pub mod objects;
pub mod reconstruct;
pub mod scene;
pub mod seed;
pub mod sensing;
#[cfg(feature = "serve")]
pub mod serve;
pub mod sim;
pub mod stage;
mod union_find;

/// The types most programs need, in one import.
pub mod prelude {
    pub use crate::gripper::GripperModel;
    pub use crate::math::*;
    pub use crate::mesh::{MeshTopology, TriMesh};
    pub use crate::objects::{Category, ObjectModel, ObjectRecipe, ObjectSet, ObjectSetParams, Split};
    pub use crate::reconstruct::{MiseParams, Normalization, OccupancyModel, ReconstructParams, ShapeMethod};
    pub use crate::scene::{Scene, SceneObject};
    pub use crate::sim::{FailureReason, Grasp, GraspConfig, Outcome, simulate_grasp, simulate_grasps};
}
