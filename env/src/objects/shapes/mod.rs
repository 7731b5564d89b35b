//! Shape parameters of each category, their sampling ranges and their mesh builders.

pub use self::bottle::BottleShape;
pub use self::bowl::BowlShape;
pub use self::can::CanShape;
pub use self::mug::MugShape;

mod bottle;
mod bowl;
mod can;
mod mug;

use crate::mesh::TriMesh;

/// What every category's shape provides: a watertight surface and its convex pieces.
pub(crate) trait Build {
    /// The surface mesh and the convex decomposition, both in the canonical frame.
    fn build(&self) -> (TriMesh, Vec<TriMesh>);
}
