//! The reconstruction methods, behind one interface.

use super::{OccupancyModel, RetrievalDatabase};

/// Where each object's shape comes from.
pub enum ShapeMethod<'a> {
    /// The scene's own meshes and poses: the oracle.
    GroundTruth,
    /// The convex hull of the object cloud: nothing learned.
    Hull,
    /// The best-fitting train-set mesh of the same category (the paper's retrieval baseline).
    Retrieval(&'a RetrievalDatabase),
    /// An occupancy model (ConvONet) through MISE, placed by inverse normalization.
    Learned {
        /// The method's name in replicas and reports, for example `convonet`.
        name: String,
        /// The model.
        model: &'a mut dyn OccupancyModel,
    },
}

impl ShapeMethod<'_> {
    /// The method's name as recorded in replicas: `ground_truth`, `hull`, `retrieval`, or the model's.
    pub fn name(&self) -> &str {
        match self {
            ShapeMethod::GroundTruth => "ground_truth",
            ShapeMethod::Hull => "hull",
            ShapeMethod::Retrieval(_) => "retrieval",
            ShapeMethod::Learned { name, .. } => name,
        }
    }
}
