use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::math::{Isometry3, Real};
use crate::objects::{Category, ObjectModel};

/// Where a scene came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SceneSource {
    /// Sampled from the object set: the ground truth.
    GroundTruth,
    /// The same objects as `scene`, at new poses (the paper's rearranged setting).
    Rearranged {
        /// Id of the scene whose objects were reused.
        scene: String,
    },
    /// A digital replica reconstructed from observations of `scene`.
    Replica {
        /// Id of the observed scene.
        scene: String,
        /// The reconstruction method (`convonet`, `retrieval`, `hull`, `ground_truth`).
        method: String,
        /// Warnings and the fallbacks taken for bad input, one line per object concerned
        /// (absent from the file when there are none).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        notes: Vec<String>,
    },
}

/// The static table: its top is the plane z = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Half extents of the table top in x and y, m (default 0.5 × 0.5).
    pub half_extents: [Real; 2],
    /// Coulomb friction of the table top (default 0.8).
    pub friction: Real,
}

impl Default for Table {
    fn default() -> Self {
        Table { half_extents: [0.5, 0.5], friction: 0.8 }
    }
}

/// One object instance placed in a scene.
#[derive(Clone, Debug)]
pub struct SceneObject {
    /// The instance's pose: canonical object frame to world.
    pub pose: Isometry3,
    /// The object (mesh, convex pieces, mass, friction), shared between scenes.
    pub model: Arc<ObjectModel>,
}

impl SceneObject {
    /// The category of the object.
    pub fn category(&self) -> Category {
        self.model.category
    }
}

/// A tabletop scene: a table and the objects standing on it.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Unique id, for example `test_0003`.
    pub id: String,
    /// How the scene was made.
    pub source: SceneSource,
    /// The seed it was sampled with.
    pub seed: u64,
    /// The table.
    pub table: Table,
    /// The objects, in a fixed order; their index + 1 is their instance id in masks.
    pub objects: Vec<SceneObject>,
}
