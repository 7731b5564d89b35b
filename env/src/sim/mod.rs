//! Physics in rapier: turning a scene into a world, and the integration settings that make
//! contacts stiff enough for grasping.

pub use self::error::SimError;
pub use self::world::{MAX_FACE_VERTICES, SceneWorld, WorldParams, resting_hull};

mod error;
pub(crate) mod world;
