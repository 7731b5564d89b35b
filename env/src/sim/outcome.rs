use serde::{Deserialize, Serialize};

use crate::math::{Isometry3, Real};

/// Why a grasp trial failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// The gripper intersects the scene at the grasp or pre-grasp pose, or hit the table while
    /// approaching.
    CollisionOnApproach,
    /// The planner found no collision-free path from the start pose to the pre-grasp pose.
    PlanningFailure,
    /// The fingers closed without touching the target from both sides.
    Empty,
    /// The target was grasped but not held above the hold height after the lift (and shake).
    Slip,
    /// The target was held, but a neighbour tilted or moved more than the limits.
    NeighbourDisturbed,
}

impl FailureReason {
    /// The snake_case name, as in JSON and Python (`collision_on_approach`, ...).
    pub fn name(self) -> &'static str {
        match self {
            FailureReason::CollisionOnApproach => "collision_on_approach",
            FailureReason::PlanningFailure => "planning_failure",
            FailureReason::Empty => "empty",
            FailureReason::Slip => "slip",
            FailureReason::NeighbourDisturbed => "neighbour_disturbed",
        }
    }
}

/// The result of one grasp trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Held after the lift, with no neighbour disturbed.
    pub is_success: bool,
    /// Why not, when `is_success` is false.
    pub failure_reason: Option<FailureReason>,
    /// Opening measured after closing, m (0 when the trial stopped earlier).
    pub width: Real,
    /// How far the target's lowest point ended above the table, m.
    pub target_height: Real,
    /// Largest neighbour tilt from its start orientation, rad.
    pub max_neighbour_tilt: Real,
    /// Largest neighbour displacement, m.
    pub max_neighbour_shift: Real,
    /// The grasp pose actually reached (the requested one plus tracking error).
    pub executed_pose: Isometry3,
    /// Length of the planned path from the start pose to the pre-grasp pose, m.
    pub path_length: Real,
    /// Physics steps simulated.
    pub steps: usize,
}
