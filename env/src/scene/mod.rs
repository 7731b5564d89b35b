//! Scenes: objects standing on a table, sampled, settled, rearranged, saved and loaded.
//!
//! A replica is a [`Scene`] too; only its [`SceneSource`] differs.

pub use self::scene::{Scene, SceneObject, SceneSource, Table};

mod scene;
