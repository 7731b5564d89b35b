use crate::math::Real;
use crate::mesh::TriMesh;

use super::Category;

/// A built object: its surface, its convex pieces for the physics, and its material.
#[derive(Clone, Debug)]
pub struct ObjectModel {
    /// Unique id within its object set (for example `mug_0042`).
    pub id: String,
    /// The category.
    pub category: Category,
    /// Watertight surface in the canonical frame: z up, resting on z = 0, centred in x and y.
    pub mesh: TriMesh,
    /// Convex decomposition of the solid, each piece a closed convex mesh in the same frame.
    pub parts: Vec<TriMesh>,
    /// Mass, kg (mesh volume × density).
    pub mass: Real,
    /// Coulomb friction coefficient.
    pub friction: Real,
}
