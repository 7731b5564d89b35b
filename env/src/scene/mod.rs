//! Scenes: objects standing on a table, sampled, settled, rearranged, saved and loaded.
//!
//! A replica is a [`Scene`] too; only its [`SceneSource`] differs.

pub use self::error::SceneError;
pub use self::format::{
    MAX_SCENE_BYTES, SCENE_FORMAT, SCENE_VERSION, load_scene, load_scene_dir, parse_scene, save_scene,
};
pub use self::rearrange::rearrange_scene;
pub use self::sample::{SceneParams, sample_scene, scene_seed};
pub use self::scene::{Scene, SceneObject, SceneSource, Table};
pub use self::scene_set::{generate_scenes, save_scene_dir};
pub use self::settle::{SettleParams, settle_scene};
#[cfg(test)]
pub(crate) use self::validate::test::scene as test_scene;
pub use self::validate::{
    FLOAT_TOLERANCE, FRICTION_RANGE, MASS_RANGE, MAX_OBJECTS, PENETRATION_TOLERANCE, REPLICA_PENETRATION_TOLERANCE,
    TABLE_HALF_EXTENT_RANGE, validate_scene,
};

mod error;
mod format;
mod rearrange;
mod sample;
// Files are named after their type, `Scene` included.
#[allow(clippy::module_inception)]
mod scene;
mod scene_set;
mod settle;
mod validate;
