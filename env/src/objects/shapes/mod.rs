//! Shape parameters of each category, their sampling ranges and their mesh builders.

pub use self::can::CanShape;

mod can;

use crate::mesh::TriMesh;

/// What every category's shape provides: a watertight surface and its convex pieces.
pub(crate) trait Build {
    /// The surface mesh and the convex decomposition, both in the canonical frame.
    fn build(&self) -> (TriMesh, Vec<TriMesh>);
}
