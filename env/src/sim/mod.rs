//! Physics in rapier: turning a scene into a world, the integration settings that make
//! contacts stiff enough for grasping, and grasp trials with a noisy planner.

pub use self::can_grasp_bench::{CanGraspVariant, can_grasp_trial_bench};
pub use self::cloud_collision::{CLOUD_COLLISION_POINTS, FingerGap, closing_extents, cloud_collisions};
pub use self::error::SimError;
pub use self::grasp::Grasp;
pub use self::grasp_config::{GraspConfig, PlannerParams};
pub use self::grasp_trial::{GraspWorld, simulate_grasp, simulate_grasps};
pub use self::outcome::{FailureReason, Outcome};
pub use self::piece_dispatcher::PieceDispatcher;
pub use self::world::{HULL_TOLERANCE, MAX_FACE_VERTICES, SceneWorld, WorldParams, collision_hull, resting_hull};

mod can_grasp_bench;
mod cloud_collision;
mod error;
mod grasp;
mod grasp_config;
mod grasp_trial;
mod outcome;
mod piece_dispatcher;
mod planner_noise;
pub(crate) mod shape_query;
pub(crate) mod world;
